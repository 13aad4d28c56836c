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
#include "formation_nodes/endpoints.hpp"
#include "formation_nodes/lockstep_collector.hpp"
#include "formation_transport/convert.hpp"
#include "formation_transport/transport.hpp"
#include "run_control.hpp"

namespace formation::world {
namespace {

namespace tp = formation::transport;

namespace runtime = formation::runtime;

namespace dds = formation::dds;
namespace timing = formation::runtime::timing;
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

/// Waitset tags of the world's thread.
enum Tag : dds_attach_t { kOutputTag = 1, kShutdownTag, kWakeTag };

/// The world's DDS endpoints, each built from the participant, the
/// rejection log and the options alone.
struct WorldEndpoints {
  WorldEndpoints(const dds::Participant& participant, tp::RejectionLog& rejections,
                 const Scenario& scenario, const WorldOptions& options)
      : outputs(participant, rejections, nodes::topic_rules::kRobotOutputAtWorld,
                {.topic_qos = tp::qos::RobotOutput(options.node.lease()),
                 .reader_qos = tp::qos::RobotOutputReader(options.node.lease()),
                 .batch = 64,
                 .check = tp::RobotOutputCheck(scenario, /*finite=*/options.realtime)}),
        failures(participant, tp::qos::RobotFailure(), 4),
        ticks(participant, tp::qos::WorldTick(options.node.lease()),
              tp::qos::WorldTick(options.node.lease())),
        obstacles(participant, tp::TopicTraits<formation_msgs_ObstacleSet>::DefaultQos(),
                  tp::qos::ObstacleSet(options.node.lease())),
        shutdown_guard(participant),
        waitset(participant),
        presence(participant, "world/present", "world_present"),
        barrier(participant, std::string(tp::kWorldNode), "world") {
    barrier.SetRejectionLog(&rejections);
  }

  nodes::Inbound<formation_msgs_RobotOutput> outputs;
  nodes::Subscription<formation_msgs_RobotFailure> failures;  ///< robots whose step failed
  nodes::Outbound<formation_msgs_WorldTick> ticks;
  nodes::Outbound<formation_msgs_ObstacleSet> obstacles;
  dds::GuardCondition shutdown_guard;
  dds::WaitSet waitset;
  tp::Barrier presence;  ///< "world/present": this process is on the domain (announced first)
  tp::Barrier barrier;   ///< "world": matched with the planner and every robot
};

/// The tick the world publishes and what it is made of (PublishTick).
struct TickState {
  explicit TickState(const Scenario& scenario) : radio(MakeWorldRadio(scenario)) {}
  std::vector<formation_msgs_RobotPose> poses;
  std::vector<formation_msgs_RelayedState> relayed;  ///< relay: tick k's states of step k-1
  formation_msgs_WorldTick last{};        ///< points into poses and relayed until the next tick
  TeamRadio radio;                        ///< relay with network.radio: link counts
  std::vector<PeerState> radio_exchange;  ///< the relayed states, ascending id
  long long radio_step = -1;              ///< last tick counted (ticks repeat)
};

/// The run directory's side of a step.
struct Recording {
  io::RunRecorder* recorder = nullptr;  ///< the run's, during RunSamples
  nodes::StepRecord record;
  std::vector<TeamEvent> events;
};

/// The wall-clock marks of the run.
struct StepClock {
  long long steady_from_step = 0;    ///< first step of the steady part of the timing
  Clock::time_point steady_start{};  ///< when its tick was about to be published
  Clock::time_point step_started{};  ///< when the current tick was published
  Clock::time_point last_repeat{};   ///< when a tick was last published or repeated
  Clock::time_point heard_at{};      ///< when the last output (or loss) was taken
};

class World {
 public:
  World(const Scenario& scenario, const WorldOptions& options, const dds::Participant& participant,
        tp::RejectionLog& rejections)
      : scenario_(scenario),
        options_(options),
        rejections_(rejections),
        dds_(participant, rejections, scenario, options),
        loop_(participant),
        collector_(scenario, {.realtime = options.realtime, .integrate = true}),
        tick_(scenario),
        control_(participant, dds_.barrier, rejections, scenario.navigation.sample_time_s,
                 options.pace, !options.realtime) {
    dds_.waitset.Attach(dds_.outputs.condition(), kOutputTag);
    dds_.waitset.Attach(dds_.shutdown_guard, kShutdownTag);
  }

  dds::GuardCondition& shutdown_guard() { return dds_.shutdown_guard; }

  int Run(const runtime::ShutdownSignals& signals) {
    signals_ = &signals;
    // Stage 0: on the domain (the others then say that the world is up and
    // waits for someone, not that it is absent).
    dds_.presence.Announce();
    // Stage 1: the environment, for every present and late robot.
    std::vector<formation_msgs_Obstacle> storage;
    dds_.obstacles.writer().Write(tp::ObstacleSetFromScenario(scenario_, storage));
    // Stage 2: start-up barrier: the planner and every robot, matched.
    StartUp();
    // Stage 3: the run.
    const std::string out = options_.out_dir.empty() ? "runs/" + scenario_.name : options_.out_dir;
    io::RunRecorder recorder(scenario_, options_.scenario_path, out);
    rec_.recorder = &recorder;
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
    const long long steady_steps = scenario_.StepCount() - clock_.steady_from_step;
    const double steady_s = std::chrono::duration<double>(wall_end - clock_.steady_start).count();
    recorder.AddTiming(
        std::chrono::duration<double>(wall_end - wall_start).count(),
        {{"steady_from_step", clock_.steady_from_step},
         {"steady_steps_per_s", static_cast<double>(steady_steps) / std::max(steady_s, 1e-9)}});
    recorder.AddMetrics("dds", DdsMetrics());
    if (tick_.radio.enabled()) {
      recorder.AddMetrics("radio",
                          io::RadioMetricsJson(tick_.radio.counts(), tick_.radio.params()));
    }
    recorder.Finish(options_.no_plots ? "" : io::DefaultPlotter());
    spdlog::info("run complete: {}", out);
    return 0;
  }

 private:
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
      dds_.barrier.Poll();
      for (const auto& entry : dds_.barrier.Ready()) seen.insert(entry.first);
      if (signals_->Requested()) throw runtime::Interrupted();
      return Clock::now() < give_up;
    };
    while (!dds_.outputs.reader().WaitForMatched(n, timing::kStartupSlice) ||
           !dds_.ticks.writer().WaitForMatched(n, timing::kStartupSlice)) {
      if (poll()) continue;
      std::vector<std::string> absent, not_ready;
      for (const std::string& name : expected) {
        if (dds_.barrier.Ready().count(name)) continue;
        (seen.count(name) || seen.count(name + "/present") ? not_ready : absent).push_back(name);
      }
      throw std::runtime_error("start-up: not matched with every process within " +
                               std::to_string(options_.node.startup_timeout_s) + " s; " +
                               (absent.empty() ? "present but not ready: " + Join(not_ready)
                                               : tp::Barrier::FormatMissing(absent)));
    }
    dds_.barrier.Announce();
    std::vector<std::string> missing = dds_.barrier.WaitForReady(expected, timing::kStartupSlice);
    while (!missing.empty() && poll()) {
      missing = dds_.barrier.WaitForReady(expected, timing::kStartupSlice);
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
          tp::WriterDirectory::MatchedParticipants(dds_.outputs.reader().Handle());
      const std::set<tp::ParticipantKey> readers =
          tp::WriterDirectory::MatchedSubscribers(dds_.ticks.writer().Handle());
      std::vector<std::string> unmatched;
      for (const std::string& name : expected) {
        const auto owner = dds_.barrier.Owner(name);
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
    clock_.steady_from_step = steps / 10;
    collector_.InitialSample(rec_.record);
    if (rec_.record.has_navigation_sample) nodes::RecordStep(*rec_.recorder, rec_.record);
    if (options_.realtime) {
      const dds::DataListener liveliness(dds_.outputs.reader().Handle(), {}, RecordLapses());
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
    if (k == clock_.steady_from_step) clock_.steady_start = Clock::now();
    if (signals_->Requested()) throw runtime::Interrupted();
    // Stage 1: scheduled faults take effect before the tick.
    rec_.events.clear();
    collector_.BeginStep(k, rec_.events);
    for (const TeamEvent& e : rec_.events) {
      spdlog::info("robot {} leaves at sample {} (scheduled)", e.robot_id, k);
    }
    rec_.recorder->RecordEvents(rec_.events);
    // Stage 2: tick k with the true poses, once the run may go on.
    HoldTick(k);
    PublishTick(k);
    dds_.barrier.Poll();  // counts announcements under names already bound
    clock_.step_started = clock_.last_repeat = Clock::now();
  }

  /// What holds tick k back before it is published: a paced lockstep run
  /// holds it until the wall clock has caught up (t_k <= pace * wall time
  /// since tick 0, restarted on resume), a paused one until the live view
  /// releases it (run_control.hpp).
  void HoldTick(long long k) { control_.WaitForPace(k); }

  /// Stages 4-6 of the current sample, once its outputs are in (stage 3,
  /// collected by CollectUntil or the lockstep listener).
  void FinishStep() {
    collector_.FinishStep(rec_.record, Clock::now());
    nodes::RecordStep(*rec_.recorder, rec_.record);
    for (const nodes::LostRobot& lost : rec_.record.lost) RecordLost(lost);
  }

  /// Tick k; relay: with the states of step k-1 the world accepted from
  /// each active robot's own writer (collector_.TickRelay).
  void PublishTick(long long k) {
    collector_.TickPoses(tick_.poses);
    tick_.relayed.clear();
    if (relay()) collector_.TickRelay(tick_.relayed);
    if (tick_.radio.enabled() && k > tick_.radio_step) {
      // The radio's per-link counts (docs/radio.md): the same pure function
      // of every relayed state as each robot evaluates on its own.
      tick_.radio_step = k;
      tick_.radio_exchange.clear();
      for (const formation_msgs_RelayedState& r : tick_.relayed) {
        tick_.radio_exchange.push_back(tp::PeerFromRelayed(r));
      }
      std::sort(tick_.radio_exchange.begin(), tick_.radio_exchange.end(),
                [](const PeerState& a, const PeerState& b) { return a.robot_id < b.robot_id; });
      tick_.radio.Receive(k, tick_.radio_exchange);
    }
    formation_msgs_WorldTick tick{};
    tick.step = k;
    tick.time_s = k * scenario_.navigation.sample_time_s;
    tick.robots._maximum = static_cast<uint32_t>(tick_.poses.size());
    tick.robots._length = static_cast<uint32_t>(tick_.poses.size());
    tick.robots._buffer = tick_.poses.data();
    tick.robots._release = false;
    tick.relayed._maximum = static_cast<uint32_t>(tick_.relayed.size());
    tick.relayed._length = static_cast<uint32_t>(tick_.relayed.size());
    tick.relayed._buffer = tick_.relayed.data();
    tick.relayed._release = false;
    dds_.ticks.writer().Write(tick);
    tick_.last =
        tick;  // points into tick_.poses and tick_.relayed, as they are until the next tick
  }

  // --- Lockstep. The outputs are handled where they arrive: a
  // DataListener on the output reader pumps on Cyclone's receive thread,
  // and the last output of step k records it and publishes tick k+1 there.
  // This thread only watches: signals, silent robots, the repeat of a
  // stalled tick (runtime::ListenerLoop).

  void RunLockstep() {
    dds_.waitset.Detach(dds_.outputs.condition());  // outputs wake the listener, not this thread
    dds_.waitset.Attach(loop_.wake(), kWakeTag);
    {
      const std::lock_guard<std::mutex> lock(loop_.mutex());
      BeginStep(0);
      Advance();
    }
    const dds::DataListener on_output(
        dds_.outputs.reader().Handle(), [this] { loop_.FromListener([this] { Pump(); }); },
        RecordLapses());
    loop_.Run(dds_.waitset, [this] {
      Pump();
      if (loop_.ended()) return;
      if (!control_.held()) {
        Watchdog();
      } else if (const auto k = control_.Released()) {
        BeginStep(*k);
        Advance();
      } else if (control_.RepeatDue()) {
        dds_.ticks.writer().Write(tick_.last);  // the robots see a live world that holds
      }
      if (signals_->Requested()) throw runtime::Interrupted();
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
    while (!loop_.ended() && !control_.held() && collector_.AllAnswered()) {
      FinishStep();
      const long long next = collector_.step() + 1;
      if (next == scenario_.StepCount()) {
        loop_.End();
        return;
      }
      if (control_.Holds(next)) return;  // paused from the live view (run_control.hpp)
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
    if (now - clock_.step_started > std::chrono::duration<double>(timeout_s)) {
      std::string silent;
      for (int id : collector_.Silent()) {
        silent += (silent.empty() ? "" : ", ") + tp::Barrier::RobotNodeName(id);
      }
      throw std::runtime_error("sample " + std::to_string(collector_.step()) +
                               ": no answer within " + std::to_string(timeout_s) +
                               " s from live robots: " + silent);
    }
    if (now - std::max({clock_.step_started, clock_.heard_at, clock_.last_repeat}) >=
        timing::kRepeatAfter) {
      dds_.ticks.writer().Write(tick_.last);
      clock_.last_repeat = now;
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
      if (signals_->Requested()) throw runtime::Interrupted();
      const auto left = deadline - Clock::now();
      if (left <= Clock::duration::zero()) break;
      dds_.waitset.Wait(triggered, std::chrono::duration_cast<dds::Duration>(left));
    }
    collector_.HoldMissing();
    std::this_thread::sleep_until(deadline);
  }

  /// Who wrote a sample for robot `robot_id`.
  Source SourceOf(const dds_sample_info_t& info, int robot_id) {
    return dds_.outputs.From(info, dds_.barrier.Owner(NodeName(robot_id)));
  }

  /// A robot's failed on-board step (robot_failure, from the robot's own
  /// participant, or from a writer already gone: the robot exits right after
  /// writing it) ends the run failed with the robot's reason, which names
  /// the robot. Checked before the outputs, so the failure is not taken
  /// for the robot's loss.
  void CheckFailures() {
    std::string reason;
    dds_.failures.reader().Take([&](const formation_msgs_RobotFailure& f,
                                    const dds_sample_info_t& info) {
      if (!info.valid_data || !reason.empty()) return;
      const nodes::RobotSlot* slot = collector_.Find(f.robot_id);
      if (!slot) return;
      const Source from = dds_.failures.From(info, dds_.barrier.Owner(NodeName(slot->robot_id)));
      if (!nodes::Takes(nodes::topic_rules::kRobotFailureAtWorld.rules, from)) {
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
    dds_.outputs.reader().Take(
        [&](const formation_msgs_RobotOutput& out, const dds_sample_info_t& info) {
          const Clock::time_point now = clock_.heard_at = Clock::now();
          const nodes::RobotSlot* slot = collector_.Find(out.robot_id);
          if (!slot) {
            dds_.outputs.admission().Reject(tp::kUnknownRobot);
            return;
          }
          const int id = slot->robot_id;
          const Source from = SourceOf(info, id);
          if (!info.valid_data) {
            // A dispose or lost writer: only the robot's own counts (an outsider
            // can dispose any instance). A writer that is gone cannot be looked
            // up: that is the robot's own, crashed or exited.
            const Verdict v =
                dds_.outputs.admission().Disposal(from, info.publication_handle, dds::IsAlive(info),
                                                  "dispose of robot " + std::to_string(id));
            if (v == Verdict::kOwnerGone) {
              if (const auto lost = collector_.WriterGone(id, now)) RecordLost(*lost);
            }
            return;
          }
          // A non-finite value from the robot's own writer (lockstep: the filter
          // lets it through) is a diverged robot, not an attack: its output is
          // recorded as the simulator records it, and the recorder stops the run
          // naming the quantity (io::FindDivergence). From anyone else: rejected.
          if (dds_.outputs.admission().RefuseContent(tp::CheckRobotOutput(out), from)) {
            collector_.CountRejected(id);
            return;
          }
          // Identified: every later sample of another writer is dropped before
          // it takes a place in the history. Counted by what is wrong with it.
          if (dds_.outputs.admission().Data(from, info.publication_handle, out.step, k, k,
                                            "robot " + std::to_string(id)) != Verdict::kAccept) {
            return;
          }
          if (collector_.Accept(out, now) == nodes::LockstepCollector::Taken::kFuture) {
            dds_.outputs.admission().Reject(tp::kStepFromFuture, "robot " + std::to_string(id));
          }
        });
  }

  /// The liveliness listener of the output reader: records each writer
  /// whose liveliness lapsed (or that left while alive) for
  /// DropLapsedOwners. A robot whose lapse is lost among a stranger's flood
  /// (beyond the queue's bound) fails the run by the step time-out instead.
  dds::DataListener::LivelinessFn RecordLapses() {
    // The changes of the start-up are in the status until it is read: reset
    // them, so that the first call reports its own change only.
    (void)dds_.outputs.reader().Liveliness();
    return lapses_.Recorder();
  }

  /// A robot's own writer whose liveliness lapsed while another writer
  /// (a restarted process with the same id, refused as an impostor) keeps
  /// the instance alive: the instance never goes not-alive, so the lapse is
  /// taken from the liveliness changes (RecordLapses), writer by writer — a
  /// writer that lapsed and one that came back alive since are told apart.
  void DropLapsedOwners() {
    for (const dds_instance_handle_t writer : lapses_.Take()) {
      const auto key = dds_.outputs.Lookup(writer);
      if (!key) continue;  // never seen: not a robot's own writer we heard from
      for (const nodes::RobotSlot& s : collector_.slots()) {
        if (!s.active) continue;
        if (nodes::Classify(key, dds_.barrier.Owner(NodeName(s.robot_id))) != Source::kOwner) {
          continue;
        }
        if (const auto lost = collector_.WriterGone(s.robot_id, Clock::now())) RecordLost(*lost);
      }
    }
  }

  /// "robot_<id>" of a scenario robot, made once.
  const std::string& NodeName(int robot_id) {
    auto [it, added] = node_names_.try_emplace(robot_id);
    if (added) it->second = tp::Barrier::RobotNodeName(robot_id);
    return it->second;
  }

  void RecordLost(const nodes::LostRobot& lost) {
    rec_.recorder->AddEvent(lost.step * scenario_.navigation.sample_time_s, lost.robot_id,
                            "robot_left",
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
            {"unknown_robot_samples", dds_.outputs.admission().Count(tp::kUnknownRobot)},
            {"rejections", rejections_.Counts()}};
  }

  const Scenario& scenario_;
  const WorldOptions& options_;
  const runtime::ShutdownSignals* signals_ = nullptr;
  tp::RejectionLog& rejections_;
  WorldEndpoints dds_;
  runtime::ListenerLoop loop_;  ///< lockstep: its lock guards the run's state
  nodes::LockstepCollector collector_;
  dds::LapsedWriters lapses_{1024, dds::LapsedWriters::Count::kLapsedOrLeft};
  std::map<int, std::string> node_names_;  ///< NodeName's
  TickState tick_;
  Recording rec_;
  StepClock clock_;
  RunControl control_;  ///< pause, step, pace (live view); built from dds_.barrier
};

}  // namespace

int RunWorld(const Scenario& scenario, const WorldOptions& options,
             runtime::ShutdownSignals& signals) {
  const dds::Participant participant(options.node.domain);
  tp::RejectionLog rejections;
  World world(scenario, options, participant, rejections);
  const runtime::ScopedWatch watch(signals, world.shutdown_guard());
  return world.Run(signals);
}

}  // namespace formation::world
