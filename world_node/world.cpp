// The world's DDS wiring. Lockstep protocol, per sample k (docs/multiprocess.md, "Clocks"):
//   world  -> WorldTick{k, poses at t_k, active flags; exchange relay: every
//             active robot's navigation state of step k-1}
//   robots -> RobotOutput{k} (navigation state after the step, torques)
//   world waits for every active robot's output k (or its loss), records
//   sample k, integrates the dynamics to t_{k+1} and publishes tick k+1 —
//   in a DDS listener, on the thread that received the last output.
// What is decided per sample (faults, collecting, finishing a step) is
// nodes::LockstepCollector's; who may write a robot's output is
// nodes::Admission's; this file takes the samples and publishes the ticks.
#include "world.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "formation_io/run_recorder.hpp"
#include "formation_io/scenario_file.hpp"
#include "formation_nodes/admission.hpp"
#include "formation_nodes/lockstep_collector.hpp"
#include "formation_transport/convert.hpp"
#include "formation_transport/transport.hpp"

namespace formation::world {
namespace {

namespace tp = formation::transport;
namespace timing = formation::transport::timing;
using nodes::Clock;
using nodes::Source;
using nodes::Verdict;

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

/// The world's copy of the radio, for the per-link counts (relay only).
TeamRadio MakeWorldRadio(const Scenario& scenario) {
  if (!scenario.network.radio.enabled || scenario.network.exchange != ExchangeMode::kRelay) {
    return {};
  }
  std::vector<int> ids;
  for (const RobotSpec& r : scenario.robots) ids.push_back(r.id);
  return TeamRadio(scenario.network.radio, scenario.navigation.sample_time_s, std::move(ids));
}

class World {
 public:
  World(const Scenario& scenario, const WorldOptions& options)
      : scenario_(scenario),
        options_(options),
        participant_(options.node.domain),
        output_filter_(std::string(tp::kRobotOutputTopic), rejections_,
                       tp::RobotOutputCheck(scenario, /*finite=*/options.realtime)),
        admission_(std::string(tp::kRobotOutputTopic), rejections_),
        collector_(scenario, {.realtime = options.realtime, .integrate = true}),
        tick_topic_(tp::MakeTopic<formation_msgs_WorldTick>(
            participant_, tp::qos::WorldTick(options.node.lease()))),
        output_topic_(tp::Filtered(tp::MakeTopic<formation_msgs_RobotOutput>(
                                       participant_, tp::qos::RobotOutput(options.node.lease())),
                                   output_filter_)),
        obstacle_topic_(tp::MakeTopic<formation_msgs_ObstacleSet>(participant_)),
        tick_writer_(participant_, tick_topic_, tp::qos::WorldTick(options.node.lease())),
        output_reader_(participant_, output_topic_,
                       tp::qos::RobotOutputReader(options.node.lease()), 64),
        obstacle_writer_(participant_, obstacle_topic_, tp::qos::ObstacleSet(options.node.lease())),
        failure_topic_(tp::MakeTopic<formation_msgs_RobotFailure>(participant_)),
        failure_reader_(participant_, failure_topic_, tp::qos::RobotFailure(), 4),
        output_condition_(output_reader_),
        shutdown_guard_(participant_),
        wake_(participant_),
        waitset_(participant_),
        presence_(participant_, "world/present", "world_present"),
        barrier_(participant_, "world", "world"),
        loop_(wake_) {
    waitset_.Attach(output_condition_, kOutputTag);
    waitset_.Attach(shutdown_guard_, kShutdownTag);
    barrier_.SetRejectionLog(&rejections_);
  }

  tp::GuardCondition& shutdown_guard() { return shutdown_guard_; }

  int Run(const tp::ShutdownSignals& signals) {
    signals_ = &signals;
    // Stage 0: on the domain (the others then say that the world is up and
    // waits for someone, not that it is absent).
    presence_.Announce();
    // Stage 1: the environment, for every present and late robot.
    std::vector<formation_msgs_Obstacle> storage;
    obstacle_writer_.Write(tp::ObstacleSetFromScenario(scenario_, storage));
    // Stage 2: start-up barrier: the planner and every robot, matched.
    StartUp();
    // Stage 3: the run.
    const std::string out = options_.out_dir.empty() ? "runs/" + scenario_.name : options_.out_dir;
    io::RunRecorder recorder(scenario_, options_.scenario_path, out);
    recorder_ = &recorder;
    const Clock::time_point wall_start = Clock::now();
    try {
      RunSamples();
    } catch (const std::exception& e) {
      recorder.Fail(e.what());
      throw;
    }
    const Clock::time_point wall_end = Clock::now();
    // Stage 4: the metrics the simulator writes too (docs/run_directory.md), and the DDS ones.
    // The steady part: from the tick of step StepCount()/10 (discovery
    // traffic and first-touch page faults have settled) to the end, as the
    // DDS floor benchmark measures after its warm-up (docs/benchmarks.md).
    const long long steady_steps = scenario_.StepCount() - steady_from_step_;
    const double steady_s = std::chrono::duration<double>(wall_end - steady_start_).count();
    recorder.AddTiming(
        std::chrono::duration<double>(wall_end - wall_start).count(),
        {{"steady_from_step", steady_from_step_},
         {"steady_steps_per_s", static_cast<double>(steady_steps) / std::max(steady_s, 1e-9)}});
    recorder.AddMetrics("dds", DdsMetrics());
    if (radio_.enabled()) {
      recorder.AddMetrics("radio", io::RadioMetricsJson(radio_.counts(), radio_.params()));
    }
    recorder.Finish(options_.no_plots ? "" : io::DefaultPlotter());
    spdlog::info("run complete: {}", out);
    return 0;
  }

 private:
  static constexpr dds_attach_t kOutputTag = 1;
  static constexpr dds_attach_t kShutdownTag = 2;
  static constexpr dds_attach_t kWakeTag = 3;

  bool robots_kind() const { return scenario_.kind != ScenarioKind::kNavigation; }
  bool relay() const { return scenario_.network.exchange == ExchangeMode::kRelay; }

  /// Waits in short slices, to answer a signal and to remember every
  /// process that announced itself (robots announce "robot_<id>/present"
  /// first), even one that has given up and left by the time this one gives
  /// up. The tick's readers are the robots (the planner reads no per-step topic).
  void StartUp() {
    std::set<std::string> expected{"planner"};
    for (const nodes::RobotSlot& s : collector_.slots()) {
      expected.insert(tp::Barrier::RobotNodeName(s.robot_id));
    }
    const auto n = static_cast<uint32_t>(collector_.slots().size());
    const Clock::time_point give_up = Clock::now() + options_.node.startup_timeout();
    std::set<std::string> seen;
    const auto poll = [&] {
      barrier_.Poll();
      for (const auto& entry : barrier_.Ready()) seen.insert(entry.first);
      if (signals_->Requested()) throw tp::Interrupted();
      return Clock::now() < give_up;
    };
    while (!output_reader_.WaitForMatched(n, timing::kStartupSlice) ||
           !tick_writer_.WaitForMatched(n, timing::kStartupSlice)) {
      if (poll()) continue;
      std::vector<std::string> absent, not_ready;
      for (const std::string& name : expected) {
        if (barrier_.Ready().count(name)) continue;
        (seen.count(name) || seen.count(name + "/present") ? not_ready : absent).push_back(name);
      }
      throw std::runtime_error("start-up: not matched with every process within " +
                               std::to_string(options_.node.startup_timeout_s) + " s; " +
                               (absent.empty() ? "present but not ready: " + Join(not_ready)
                                               : tp::Barrier::FormatMissing(absent)));
    }
    barrier_.Announce();
    std::vector<std::string> missing = barrier_.WaitForReady(expected, timing::kStartupSlice);
    while (!missing.empty() && poll()) {
      missing = barrier_.WaitForReady(expected, timing::kStartupSlice);
    }
    if (!missing.empty()) {
      throw std::runtime_error("start-up: not ready within " +
                               std::to_string(options_.node.startup_timeout_s) + " s; " +
                               tp::Barrier::FormatMissing(missing));
    }
    // The matched counts above would include an outsider's endpoints: every
    // robot's output writer and tick reader must be matched from the
    // participant that announced that name (the planner: announced only).
    for (;;) {
      const std::set<tp::ParticipantKey> writers =
          tp::WriterDirectory::MatchedParticipants(output_reader_.Handle());
      const std::set<tp::ParticipantKey> readers =
          tp::WriterDirectory::MatchedSubscribers(tick_writer_.Handle());
      std::vector<std::string> unmatched;
      for (const std::string& name : expected) {
        const auto owner = barrier_.Owner(name);
        if (!owner) {
          unmatched.push_back(name);
        } else if (name != "planner" && (!readers.count(*owner) || !writers.count(*owner))) {
          unmatched.push_back(name);
        }
      }
      if (unmatched.empty()) break;
      if (!poll()) {
        throw std::runtime_error("start-up: ready but not matched (by participant) with " +
                                 Join(unmatched) + " within " +
                                 std::to_string(options_.node.startup_timeout_s) + " s");
      }
      std::this_thread::sleep_for(timing::kStartupPoll);
    }
    spdlog::info("all {} robots and the planner are ready; running {} samples ({}, exchange {})", n,
                 scenario_.StepCount(), options_.realtime ? "real time" : "lockstep",
                 io::ExchangeName(scenario_.network.exchange));
  }

  void RunSamples() {
    const double dt = scenario_.navigation.sample_time_s;
    const long long steps = scenario_.StepCount();
    steady_from_step_ = steps / 10;
    collector_.InitialSample(record_);
    if (record_.has_navigation_sample) nodes::RecordStep(*recorder_, record_);
    if (options_.realtime) {
      const tp::DataListener liveliness(output_reader_.Handle(), {}, RecordLapses());
      const Clock::time_point start = Clock::now();
      for (long long k = 0; k < steps; ++k) {
        BeginStep(k);
        const Clock::time_point deadline = start + std::chrono::duration_cast<Clock::duration>(
                                                       std::chrono::duration<double>((k + 1) * dt));
        CollectUntil(deadline);
        FinishStep();
      }
    } else {
      RunLockstep();
    }
  }

  /// Stages 1-2 of sample k: scheduled faults, then tick k with the true poses.
  void BeginStep(long long k) {
    if (k == steady_from_step_) steady_start_ = Clock::now();
    if (signals_->Requested()) throw tp::Interrupted();
    // Stage 1: scheduled faults take effect before the tick.
    events_.clear();
    collector_.BeginStep(k, events_);
    for (const TeamEvent& e : events_) {
      spdlog::info("robot {} leaves at sample {} (scheduled)", e.robot_id, k);
    }
    recorder_->RecordEvents(events_);
    // Stage 2: tick k with the true poses; a paced lockstep run holds it
    // until the wall clock has caught up (t_k <= pace * wall time since tick 0).
    if (options_.pace > 0) {
      if (k == 0) pace_start_ = Clock::now();
      std::this_thread::sleep_until(
          pace_start_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                            k * scenario_.navigation.sample_time_s / options_.pace)));
    }
    PublishTick(k);
    barrier_.Poll();  // counts announcements under names already bound
    step_started_ = last_repeat_ = Clock::now();
  }

  /// Stages 4-6 of the current sample, once its outputs are in (stage 3,
  /// collected by CollectUntil or the lockstep listener).
  void FinishStep() {
    collector_.FinishStep(record_, Clock::now());
    nodes::RecordStep(*recorder_, record_);
    for (const nodes::LostRobot& lost : record_.lost) RecordLost(lost);
  }

  /// Tick k; relay: with the states of step k-1 the world accepted from
  /// each active robot's own writer (collector_.TickRelay).
  void PublishTick(long long k) {
    collector_.TickPoses(poses_);
    relayed_.clear();
    if (relay()) collector_.TickRelay(relayed_);
    if (radio_.enabled() && k > radio_step_) {
      // The radio's per-link counts (docs/radio.md): the same pure function
      // of every relayed state as each robot evaluates on its own.
      radio_step_ = k;
      radio_exchange_.clear();
      for (const formation_msgs_RelayedState& r : relayed_) {
        radio_exchange_.push_back(tp::PeerFromRelayed(r));
      }
      std::sort(radio_exchange_.begin(), radio_exchange_.end(),
                [](const PeerState& a, const PeerState& b) { return a.robot_id < b.robot_id; });
      radio_.Receive(k, radio_exchange_);
    }
    formation_msgs_WorldTick tick{};
    tick.step = k;
    tick.time_s = k * scenario_.navigation.sample_time_s;
    tick.robots._maximum = static_cast<uint32_t>(poses_.size());
    tick.robots._length = static_cast<uint32_t>(poses_.size());
    tick.robots._buffer = poses_.data();
    tick.robots._release = false;
    tick.relayed._maximum = static_cast<uint32_t>(relayed_.size());
    tick.relayed._length = static_cast<uint32_t>(relayed_.size());
    tick.relayed._buffer = relayed_.data();
    tick.relayed._release = false;
    tick_writer_.Write(tick);
    last_tick_ = tick;  // points into poses_ and relayed_, as they are until the next tick
  }

  // --- Lockstep. The outputs are handled where they arrive: a
  // DataListener on the output reader pumps on Cyclone's receive thread,
  // and the last output of step k records it and publishes tick k+1 there.
  // This thread only watches: signals, silent robots, the repeat of a
  // stalled tick (tp::ListenerLoop).

  void RunLockstep() {
    waitset_.Detach(output_condition_);  // outputs wake the listener, not this thread
    waitset_.Attach(wake_, kWakeTag);
    {
      const std::lock_guard<std::mutex> lock(loop_.mutex());
      BeginStep(0);
      Advance();
    }
    const tp::DataListener on_output(
        output_reader_.Handle(), [this] { loop_.FromListener([this] { Pump(); }); },
        RecordLapses());
    loop_.Run(waitset_, [this] {
      Pump();
      if (loop_.ended()) return;
      Watchdog();
      if (signals_->Requested()) throw tp::Interrupted();
    });
  }

  /// Stage 3 of the current sample: takes the outputs (and losses), then
  /// finishes every sample whose outputs are all in.
  void Pump() {
    CheckFailures();
    Drain();
    DropLapsedOwners();
    Advance();
  }

  void Advance() {
    while (!loop_.ended() && collector_.AllAnswered()) {
      FinishStep();
      const long long next = collector_.step() + 1;
      if (next == scenario_.StepCount()) {
        loop_.End();
        return;
      }
      BeginStep(next);
    }
  }

  /// The node thread's checks: a live robot silent for the step time-out,
  /// and the repeat of a tick when no output arrived for a while
  /// (timing::kRepeatAfter; robots ignore a repeat of a tick they answered).
  void Watchdog() {
    const Clock::time_point now = Clock::now();
    const double timeout_s = options_.step_timeout_s > 0
                                 ? options_.step_timeout_s
                                 : timing::kSilentLeases * options_.node.lease_s;
    if (now - step_started_ > std::chrono::duration<double>(timeout_s)) {
      std::string silent;
      for (int id : collector_.Silent()) {
        silent += (silent.empty() ? "" : ", ") + tp::Barrier::RobotNodeName(id);
      }
      throw std::runtime_error("sample " + std::to_string(collector_.step()) +
                               ": no answer within " + std::to_string(timeout_s) +
                               " s from live robots: " + silent);
    }
    if (now - std::max({step_started_, heard_at_, last_repeat_}) >= timing::kRepeatAfter) {
      tick_writer_.Write(last_tick_);
      last_repeat_ = now;
    }
  }

  /// Real time: takes what arrives until the deadline; robots that miss it
  /// keep their last torques and are counted late.
  void CollectUntil(Clock::time_point deadline) {
    dds_attach_t triggered[4];
    while (true) {
      CheckFailures();
      Drain();
      DropLapsedOwners();
      if (collector_.AllAnswered()) break;
      if (signals_->Requested()) throw tp::Interrupted();
      const auto left = deadline - Clock::now();
      if (left <= Clock::duration::zero()) break;
      waitset_.Wait(triggered, std::chrono::duration_cast<tp::Duration>(left));
    }
    collector_.HoldMissing();
    std::this_thread::sleep_until(deadline);
  }

  /// Who wrote a sample for robot `robot_id`.
  Source SourceOf(const dds_sample_info_t& info, int robot_id) {
    return nodes::Classify(directory_.Lookup(output_reader_.Handle(), info.publication_handle),
                           barrier_.Owner(NodeName(robot_id)));
  }

  /// A robot's failed on-board step (robot_failure, from the robot's own
  /// participant, or from a writer already gone: the robot exits right after
  /// writing it) ends the run failed with the robot's reason, which names
  /// the robot. Checked before the outputs, so the failure is not taken
  /// for the robot's loss.
  void CheckFailures() {
    std::string reason;
    failure_reader_.Take([&](const formation_msgs_RobotFailure& f, const dds_sample_info_t& info) {
      if (!info.valid_data || !reason.empty()) return;
      const nodes::RobotSlot* slot = collector_.Find(f.robot_id);
      if (!slot) return;
      const Source from =
          nodes::Classify(directory_.Lookup(failure_reader_.Handle(), info.publication_handle),
                          barrier_.Owner(NodeName(slot->robot_id)));
      if (from != Source::kOwner && from != Source::kGone) {
        spdlog::warn("ignored a robot_failure for robot {} not from its own participant",
                     f.robot_id);
        return;
      }
      const std::size_t n = strnlen(f.reason, sizeof(f.reason));
      reason.assign(f.reason, n);
      if (reason.empty()) reason = "robot " + std::to_string(f.robot_id) + " failed";
      spdlog::error("robot {} failed at sample {}", f.robot_id, f.step);
    });
    if (!reason.empty()) throw std::runtime_error(reason);
  }

  /// Takes every pending output: current ones are kept, stale or malformed
  /// ones counted, lost writers end their robot.
  void Drain() {
    const long long k = collector_.step();
    output_reader_.Take([&](const formation_msgs_RobotOutput& out, const dds_sample_info_t& info) {
      const Clock::time_point now = heard_at_ = Clock::now();
      const nodes::RobotSlot* slot = collector_.Find(out.robot_id);
      if (!slot) {
        admission_.Reject(tp::kUnknownRobot);
        return;
      }
      const int id = slot->robot_id;
      const Source from = SourceOf(info, id);
      if (!info.valid_data) {
        // A dispose or lost writer: only the robot's own counts (an outsider
        // can dispose any instance). A writer that is gone cannot be looked
        // up: that is the robot's own, crashed or exited.
        const Verdict v =
            admission_.Disposal(from, tp::IsAlive(info), "dispose of robot " + std::to_string(id));
        if (v == Verdict::kRejectDeny) output_filter_.Deny(info.publication_handle);
        if (v == Verdict::kOwnerGone) {
          if (const auto lost = collector_.WriterGone(id, now)) RecordLost(*lost);
        }
        return;
      }
      // A non-finite value from the robot's own writer (lockstep: the filter
      // lets it through) is a diverged robot, not an attack: its output is
      // recorded as the simulator records it, and the recorder stops the run
      // naming the quantity (io::FindDivergence). From anyone else: rejected.
      if (const std::string why = tp::CheckRobotOutput(out); nodes::RefusesContent(why, from)) {
        collector_.CountRejected(id);
        admission_.Reject(why);
        return;
      }
      // Identified: every later sample of another writer is dropped before
      // it takes a place in the history. Counted by what is wrong with it.
      const Verdict v = admission_.Data(from, out.step, k, k, "robot " + std::to_string(id));
      if (v == Verdict::kRejectDeny) output_filter_.Deny(info.publication_handle);
      if (v != Verdict::kAccept) return;
      if (collector_.Accept(out, now) == nodes::LockstepCollector::Taken::kFuture) {
        admission_.Reject(tp::kStepFromFuture, "robot " + std::to_string(id));
      }
    });
  }

  /// The liveliness listener of the output reader: records each writer
  /// whose liveliness lapsed (or that left while alive), one change at a
  /// time, for DropLapsedOwners. Bounded: beyond kMaxLapsed changes between
  /// two pumps (a stranger's flood of short-lived writers) the rest are not
  /// recorded; a robot whose lapse is lost among them fails the run by the
  /// step time-out instead.
  tp::DataListener::LivelinessFn RecordLapses() {
    // The changes of the start-up are in the status until it is read: reset
    // them, so that the first call reports its own change only.
    (void)output_reader_.Liveliness();
    return [this](const dds_liveliness_changed_status_t& change) {
      if (change.alive_count_change >= 0 && change.not_alive_count_change <= 0) return;
      const std::lock_guard<std::mutex> lock(lapses_mutex_);
      if (lapses_.size() < kMaxLapsed) lapses_.push_back(change.last_publication_handle);
      has_lapses_.store(true, std::memory_order_release);
    };
  }

  /// A robot's own writer whose liveliness lapsed while another writer
  /// (a restarted process with the same id, refused as an impostor) keeps
  /// the instance alive: the instance never goes not-alive, so the lapse is
  /// taken from the liveliness changes (RecordLapses), writer by writer — a
  /// writer that lapsed and one that came back alive since are told apart.
  void DropLapsedOwners() {
    if (!has_lapses_.load(std::memory_order_acquire)) return;
    {
      const std::lock_guard<std::mutex> lock(lapses_mutex_);
      lapses_taken_.swap(lapses_);
      has_lapses_.store(false, std::memory_order_relaxed);
    }
    for (const dds_instance_handle_t writer : lapses_taken_) {
      const auto key = directory_.Lookup(output_reader_.Handle(), writer);
      if (!key) continue;  // never seen: not a robot's own writer we heard from
      for (const nodes::RobotSlot& s : collector_.slots()) {
        if (!s.active) continue;
        if (nodes::Classify(key, barrier_.Owner(NodeName(s.robot_id))) != Source::kOwner) {
          continue;
        }
        if (const auto lost = collector_.WriterGone(s.robot_id, Clock::now())) RecordLost(*lost);
      }
    }
    lapses_taken_.clear();
  }

  /// "robot_<id>" of a scenario robot, made once.
  const std::string& NodeName(int robot_id) {
    auto [it, added] = node_names_.try_emplace(robot_id);
    if (added) it->second = tp::Barrier::RobotNodeName(robot_id);
    return it->second;
  }

  void RecordLost(const nodes::LostRobot& lost) {
    recorder_->AddEvent(lost.step * scenario_.navigation.sample_time_s, lost.robot_id, "robot_left",
                        "liveliness lost after " + std::to_string(lost.latency_s) + " s");
    spdlog::warn("robot {} lost at sample {} (no live writer; {:.3f} s after its last output)",
                 lost.robot_id, lost.step, lost.latency_s);
  }

  nlohmann::json DdsMetrics() const {
    nlohmann::json robots = nlohmann::json::array();
    for (const nodes::RobotSlot& s : collector_.slots()) {
      robots.push_back({{"robot_id", s.robot_id},
                        {"late_samples", s.late_samples},
                        {"rejected_samples", s.rejected_samples}});
    }
    nlohmann::json lost = nlohmann::json::array();
    for (const nodes::LostRobot& l : collector_.lost()) {
      lost.push_back(
          {{"robot_id", l.robot_id}, {"sample", l.step}, {"detection_latency_s", l.latency_s}});
    }
    return {{"clock", options_.realtime ? "realtime" : "lockstep"},
            {"exchange", io::ExchangeName(scenario_.network.exchange)},
            {"robots", robots},
            {"lost", lost},
            {"unknown_robot_samples", admission_.Count(tp::kUnknownRobot)},
            {"rejections", rejections_.Counts()}};
  }

  const Scenario& scenario_;
  const WorldOptions& options_;
  const tp::ShutdownSignals* signals_ = nullptr;
  tp::Participant participant_;
  tp::RejectionLog rejections_;  // before the filter and the barrier that count into it
  tp::SampleFilter<formation_msgs_RobotOutput>
      output_filter_;  // before the topic it is installed on
  nodes::Admission admission_;
  nodes::LockstepCollector collector_;
  tp::WriterDirectory directory_;
  tp::Topic<formation_msgs_WorldTick> tick_topic_;
  tp::Topic<formation_msgs_RobotOutput> output_topic_;
  tp::Topic<formation_msgs_ObstacleSet> obstacle_topic_;
  tp::Writer<formation_msgs_WorldTick> tick_writer_;
  tp::Reader<formation_msgs_RobotOutput> output_reader_;
  tp::Writer<formation_msgs_ObstacleSet> obstacle_writer_;
  tp::Topic<formation_msgs_RobotFailure> failure_topic_;
  tp::Reader<formation_msgs_RobotFailure> failure_reader_;  ///< robots whose on-board step failed
  tp::ReadCondition output_condition_;
  tp::GuardCondition shutdown_guard_;
  tp::GuardCondition wake_;  ///< set by the listener when the run has ended or failed
  tp::WaitSet waitset_;
  tp::Barrier presence_;  ///< "world/present": this process is on the domain (announced first)
  tp::Barrier barrier_;
  static constexpr std::size_t kMaxLapsed = 1024;
  std::mutex lapses_mutex_;                          ///< guards lapses_ (the liveliness listener)
  std::vector<dds_instance_handle_t> lapses_;        ///< writers that lapsed, not yet handled
  std::atomic<bool> has_lapses_{false};              ///< lapses_ is not empty
  tp::ListenerLoop loop_;                            ///< lockstep: guards everything below
  std::vector<dds_instance_handle_t> lapses_taken_;  ///< DropLapsedOwners' batch
  std::map<int, std::string> node_names_;            ///< NodeName's
  std::vector<formation_msgs_RobotPose> poses_;
  std::vector<formation_msgs_RelayedState> relayed_;  ///< relay: tick k's states of step k-1
  TeamRadio radio_ = MakeWorldRadio(scenario_);       ///< relay with network.radio: link counts
  std::vector<PeerState> radio_exchange_;             ///< the relayed states, ascending id
  long long radio_step_ = -1;                         ///< last tick counted (ticks repeat)
  formation_msgs_WorldTick last_tick_{};
  io::RunRecorder* recorder_ = nullptr;
  nodes::StepRecord record_;
  std::vector<TeamEvent> events_;
  long long steady_from_step_ = 0;    ///< first step of the steady part of the timing
  Clock::time_point steady_start_{};  ///< when its tick was about to be published
  Clock::time_point pace_start_{};    ///< --pace: wall time of tick 0
  Clock::time_point step_started_{}, last_repeat_{};
  Clock::time_point heard_at_{};  ///< when the last output (or loss) was taken
};

}  // namespace

int RunWorld(const Scenario& scenario, const WorldOptions& options,
             transport::ShutdownSignals& signals) {
  World world(scenario, options);
  const transport::ScopedWatch watch(signals, world.shutdown_guard());
  return world.Run(signals);
}

}  // namespace formation::world
