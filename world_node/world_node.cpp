// world_node: the world of a multi-process run. It owns the obstacles and
// every robot's true state, integrates the differential-drive dynamics from
// the robots' torques, paces the run (lockstep or real time), and writes the
// run directory with the same recorder as the single-process simulator.
//
// Lockstep protocol, per sample k (README.md, "Clocks"):
//   world  -> WorldTick{k, poses at t_k, active flags}
//   robots -> RobotOutput{k} (navigation state after the step, torques)
//   world waits for every active robot's output k (or its loss), records
//   sample k, integrates the dynamics to t_{k+1} and publishes tick k+1 —
//   in a DDS listener, on the thread that received the last output.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "formation/team.hpp"
#include "formation_io/run_recorder.hpp"
#include "formation_io/scenario_file.hpp"
#include "formation_transport/convert.hpp"
#include "formation_transport/node_runtime.hpp"
#include "formation_transport/transport.hpp"

namespace {

using namespace formation;
namespace tp = formation::transport;
using Clock = std::chrono::steady_clock;

struct WorldOptions {
  std::string scenario_path;  ///< scenario YAML file
  std::string out_dir;        ///< run directory (default runs/<name>)
  bool realtime = false;      ///< pace by the wall clock instead of lockstep
  double pace = 0;  ///< lockstep: sim time never ahead of pace x wall time; 0 = unpaced
  bool no_plots = false;      ///< skip the plots
  bool check = false;         ///< only validate the scenario
  bool list_robots = false;   ///< only validate and print the robot ids, one per line
  double step_timeout_s =
      0;  ///< lockstep: give up on a silent live robot after this [s]; 0 = 20 leases
  tp::NodeOptions node;
};

std::string DefaultPlotter() {
  if (const char* env = std::getenv("FORMATION_PLOTTER")) return env;
  return "/usr/bin/python3 '" FORMATION_SOURCE_DIR "/tools/plot_run.py'";
}

using tp::Filtered;

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

/// What the world knows about one robot.
struct RobotSlot {
  int robot_id = 0;
  bool active = true;
  RobotState pose;
  bool has_output = false;            ///< output of the current step received
  formation_msgs_RobotOutput now{};   ///< output of the current step
  formation_msgs_RobotOutput prev{};  ///< output of the previous step (or the initial state)
  Clock::time_point last_heard{};
  long long late_samples = 0;      ///< real time: outputs that missed their tick
  long long rejected_samples = 0;  ///< failed validation
  bool leaves_after_step = false;  ///< its writer left after it answered the current step
};

class World {
 public:
  World(const Scenario& scenario, const WorldOptions& options)
      : scenario_(scenario),
        options_(options),
        participant_(options.node.domain),
        output_filter_(std::string(tp::kRobotOutputTopic), rejections_,
                       tp::RobotOutputCheck(scenario)),
        tick_topic_(tp::MakeTopic<formation_msgs_WorldTick>(
            participant_, tp::qos::WorldTick(options.node.lease()))),
        output_topic_(Filtered(tp::MakeTopic<formation_msgs_RobotOutput>(
                                   participant_, tp::qos::RobotOutput(options.node.lease())),
                               output_filter_)),
        obstacle_topic_(tp::MakeTopic<formation_msgs_ObstacleSet>(participant_)),
        tick_writer_(participant_, tick_topic_, tp::qos::WorldTick(options.node.lease())),
        output_reader_(participant_, output_topic_,
                       tp::qos::RobotOutputReader(options.node.lease()), 64),
        obstacle_writer_(participant_, obstacle_topic_, tp::qos::ObstacleSet(options.node.lease())),
        output_condition_(output_reader_),
        shutdown_guard_(participant_),
        wake_(participant_),
        waitset_(participant_),
        barrier_(participant_, "world", "world") {
    waitset_.Attach(output_condition_, kOutputTag);
    waitset_.Attach(shutdown_guard_, kShutdownTag);
    barrier_.SetRejectionLog(&rejections_);
    for (const RobotSpec& r : scenario.robots) {
      RobotSlot slot;
      slot.robot_id = r.id;
      slot.pose.x_m = r.position_m.x();
      slot.pose.y_m = r.position_m.y();
      slot.pose.theta_rad = r.heading_rad;
      // The exchange at sample 0: every agent at rest at its initial position.
      slot.prev = tp::MakeRobotOutput(r.id, -1, 0.0, MakeAgentState(r.position_m),
                                      scenario.centre_initial, scenario.navigation, nullptr);
      slots_.push_back(slot);
      index_[r.id] = slots_.size() - 1;
    }
    poses_.resize(slots_.size());
  }

  tp::GuardCondition& shutdown_guard() { return shutdown_guard_; }

  int Run(const tp::ShutdownSignals& signals) {
    signals_ = &signals;
    // Stage 1: the environment, for every present and late robot.
    std::vector<formation_msgs_Obstacle> storage;
    obstacle_writer_.Write(tp::ObstacleSetFromScenario(scenario_, storage));

    // Stage 2: start-up barrier: the planner and every robot, matched.
    std::set<std::string> expected{"planner"};
    for (const RobotSlot& s : slots_) expected.insert(tp::Barrier::RobotNodeName(s.robot_id));
    // Waits in short slices, to answer a signal and to remember every process
    // that announced itself (robots announce "robot_<id>/present" first),
    // even one that has given up and left by the time this one gives up.
    // The tick's readers are the robots (the planner reads no per-step topic).
    const auto n = static_cast<uint32_t>(slots_.size());
    const Clock::time_point give_up = Clock::now() + options_.node.startup_timeout();
    std::set<std::string> seen;
    const auto poll = [&] {
      barrier_.Poll();
      for (const auto& entry : barrier_.Ready()) seen.insert(entry.first);
      if (signals.Requested()) throw Interrupted();
      return Clock::now() < give_up;
    };
    while (!output_reader_.WaitForMatched(n, kStartupSlice) ||
           !tick_writer_.WaitForMatched(n, kStartupSlice)) {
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
    std::vector<std::string> missing = barrier_.WaitForReady(expected, kStartupSlice);
    while (!missing.empty() && poll()) missing = barrier_.WaitForReady(expected, kStartupSlice);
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
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    spdlog::info("all {} robots and the planner are ready; running {} samples ({})", n,
                 scenario_.StepCount(), options_.realtime ? "real time" : "lockstep");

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
    const double wall_s = std::chrono::duration<double>(wall_end - wall_start).count();
    // Stage 4: the metrics the simulator writes too (docs/run_directory.md), and the DDS ones.
    // The steady part: from the tick of step StepCount()/10 (discovery
    // traffic and first-touch page faults have settled) to the end, as the
    // DDS floor benchmark measures after its warm-up (docs/benchmarks.md).
    const long long steady_steps = scenario_.StepCount() - steady_from_step_;
    const double steady_s = std::chrono::duration<double>(wall_end - steady_start_).count();
    recorder.AddMetrics(
        "timing", "{\"wall_s\": " + std::to_string(wall_s) + ", \"real_time_factor\": " +
                      std::to_string(scenario_.duration_s / std::max(wall_s, 1e-9)) +
                      ", \"steady_from_step\": " + std::to_string(steady_from_step_) +
                      ", \"steady_steps_per_s\": " +
                      std::to_string(static_cast<double>(steady_steps) / std::max(steady_s, 1e-9)) +
                      "}");
    AddDdsMetrics(recorder);
    recorder.Finish(options_.no_plots ? "" : DefaultPlotter());
    spdlog::info("run complete: {}", out);
    return 0;
  }

  struct Interrupted : std::runtime_error {
    Interrupted() : std::runtime_error("interrupted by a signal") {}
  };

 private:
  static constexpr dds_attach_t kOutputTag = 1;
  static constexpr dds_attach_t kShutdownTag = 2;
  static constexpr dds_attach_t kWakeTag = 3;
  static constexpr std::chrono::milliseconds kStartupSlice{
      100};  ///< start-up waits, between checks

  bool robots_kind() const { return scenario_.kind != ScenarioKind::kNavigation; }

  void RunSamples() {
    const double dt = scenario_.navigation.sample_time_s;
    const long long steps = scenario_.StepCount();
    schedule_ = ToSteps(scenario_.schedule, dt);
    std::vector<int> ids;
    for (const RobotSlot& s : slots_) ids.push_back(s.robot_id);
    tracking_.emplace(ids);
    steady_from_step_ = steps / 10;
    if (!robots_kind()) RecordNavigationSample(0, rows_, team_);
    if (options_.realtime) {
      const Clock::time_point start = Clock::now();
      for (long long k = 0; k < steps; ++k) {
        BeginStep(k);
        const Clock::time_point deadline = start + std::chrono::duration_cast<Clock::duration>(
                                                       std::chrono::duration<double>((k + 1) * dt));
        CollectUntil(k, deadline);
        FinishStep(k);
      }
    } else {
      RunLockstep();
    }
    if (robots_kind()) recorder_->AddTrackingMetrics(*tracking_);
  }

  /// Stages 1-2 of sample k: scheduled faults, then tick k with the true poses.
  void BeginStep(long long k) {
    if (k == steady_from_step_) steady_start_ = Clock::now();
    if (signals_->Requested()) throw Interrupted();
    const double dt = scenario_.navigation.sample_time_s;
    // Stage 1: scheduled faults take effect before the tick.
    for (const FaultSpec& fault : scenario_.faults) {
      if (FaultStep(fault, dt) != k) continue;
      RobotSlot& s = slots_[index_.at(fault.robot_id)];
      if (!s.active) continue;
      s.active = false;
      recorder_->AddEvent(k * dt, s.robot_id, "robot_left", "scheduled");
      spdlog::info("robot {} leaves at sample {} (scheduled)", s.robot_id, k);
    }
    // Stage 2: tick k with the true poses; a paced lockstep run holds it
    // until the wall clock has caught up (t_k <= pace * wall time since tick 0).
    if (options_.pace > 0) {
      if (k == 0) pace_start_ = Clock::now();
      std::this_thread::sleep_until(
          pace_start_ + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(k * dt / options_.pace)));
    }
    PublishTick(k);
    barrier_.Poll();  // counts announcements under names already bound
    step_started_ = last_repeat_ = Clock::now();
  }

  /// Stages 4-6 of sample k, once its outputs are in (stage 3, collected
  /// by CollectUntil or the lockstep listener).
  void FinishStep(long long k) {
    const double dt = scenario_.navigation.sample_time_s;
    const long long steps = scenario_.StepCount();
    // Stage 4: record sample k (robots) or k+1 (navigation), with the events.
    if (robots_kind()) {
      rows_.clear();
      team_.clear();
      positions_.clear();
      const bool batch_end = scenario_.kind == ScenarioKind::kIntegrated &&
                             LocateStep(schedule_, k + 1).j == 0 &&
                             LocateStep(schedule_, k + 1).batch >= 0;
      bool batch_logged = false;
      for (RobotSlot& s : slots_) {
        if (!s.active || !s.has_output) continue;
        ZoneAndModeEvents(k, s);
        if (s.now.batch_started && !batch_logged) {
          recorder_->AddEvent(k * dt, -1, "batch_start", "");
          batch_logged = true;
        }
        const MemberSample sample = ToSample(s);
        rows_.push_back(io::RobotRow(k * dt, sample));
        team_.push_back(sample.nav);
        positions_.push_back(Vec2(s.pose.x_m, s.pose.y_m));
        tracking_->Add(s.robot_id, s.pose, sample.out.reference, sample.out.tracking,
                       scenario_.robot, dt, batch_end);
      }
      tracking_->AddTeam(positions_, scenario_.navigation.obstacles);
      recorder_->AddSample(k, rows_, team_);
      // Stage 5: integrate every active robot's dynamics to t_{k+1}.
      for (RobotSlot& s : slots_) {
        if (!s.active) continue;
        const WheelTorques torques{s.now.tau_left_Nm, s.now.tau_right_Nm};
        s.pose = StepRobot(scenario_.robot, s.pose, torques,
                           DisturbanceTorque(scenario_.disturbance, k * dt, s.robot_id), dt,
                           scenario_.robot_substeps);
      }
    } else {
      for (RobotSlot& s : slots_) {
        if (s.active && s.has_output) ZoneAndModeEvents(k, s);
      }
    }
    // Stage 6: this step's outputs become the exchange of the next.
    for (RobotSlot& s : slots_) {
      if (s.has_output) s.prev = s.now;
      s.has_output = false;
      if (s.leaves_after_step && s.active && k + 1 < steps) RobotLost(k + 1, s);
      s.leaves_after_step = false;
    }
    if (!robots_kind()) RecordNavigationSample(k + 1, rows_, team_);
  }

  // --- Lockstep. The outputs are handled where they arrive: a
  // DataListener on the output reader calls Pump() on Cyclone's receive
  // thread, and the last output of step k records it and publishes tick
  // k+1 there (one thread wake-up per sample less than a waitset:
  // docs/benchmarks.md). This thread only watches: signals, silent robots,
  // the repeat of a stalled tick. The run's state is guarded by mutex_.

  void RunLockstep() {
    waitset_.Detach(output_condition_);  // outputs wake the listener, not this thread
    waitset_.Attach(wake_, kWakeTag);
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      BeginStep(0);
      Advance();
    }
    const tp::DataListener on_output(output_reader_.Handle(), [this] { PumpFromListener(); });
    dds_attach_t triggered[4];
    while (true) {
      {
        const std::lock_guard<std::mutex> lock(mutex_);
        if (error_) std::rethrow_exception(error_);
        if (done_) return;
        try {
          Pump();
          if (done_) return;
          Watchdog();
          if (signals_->Requested()) throw Interrupted();
        } catch (...) {
          // The run ends here: the listeners do nothing more (they may still
          // be called until the DataListeners are gone, while this unwinds).
          done_ = true;
          throw;
        }
      }
      waitset_.Wait(triggered, std::chrono::milliseconds(100));
      wake_.Take();
    }
  }

  void PumpFromListener() {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (done_ || error_) return;
    try {
      Pump();
    } catch (...) {
      error_ = std::current_exception();  // rethrown by RunLockstep on the node's thread
    }
    if (done_ || error_) wake_.Set(true);
  }

  /// Stage 3 of the current sample: takes the outputs (and losses), then
  /// finishes every sample whose outputs are all in.
  void Pump() {
    Drain(k_);
    DropLapsedOwners(k_);
    Advance();
  }

  void Advance() {
    while (!done_ && AllAnswered()) {
      FinishStep(k_);
      if (++k_ == scenario_.StepCount()) {
        done_ = true;
        return;
      }
      BeginStep(k_);
    }
  }

  /// The node thread's checks: a live robot silent for the step time-out,
  /// and the repeat of a tick when no output arrived for 100 ms (nothing is lost on
  /// a reliable link, but an outsider's burst can push a tick out of a
  /// robot's history before the robot identifies it; robots ignore a repeat
  /// of a tick they already answered).
  void Watchdog() {
    const Clock::time_point now = Clock::now();
    const double timeout_s =
        options_.step_timeout_s > 0 ? options_.step_timeout_s : 20 * options_.node.lease_s;
    if (now - step_started_ > std::chrono::duration<double>(timeout_s)) {
      std::string silent;
      for (const RobotSlot& s : slots_) {
        if (s.active && !s.has_output)
          silent += (silent.empty() ? "" : ", ") + tp::Barrier::RobotNodeName(s.robot_id);
      }
      throw std::runtime_error("sample " + std::to_string(k_) + ": no answer within " +
                               std::to_string(timeout_s) + " s from live robots: " + silent);
    }
    if (now - std::max({step_started_, heard_at_, last_repeat_}) >=
        std::chrono::milliseconds(100)) {
      tick_writer_.Write(last_tick_);
      last_repeat_ = now;
    }
  }

  /// Navigation runs: sample k holds the navigation states after step k-1.
  void RecordNavigationSample(long long k, std::vector<io::TrajectoryRow>& rows,
                              std::vector<PeerState>& team) {
    rows.clear();
    team.clear();
    for (const RobotSlot& s : slots_) {
      if (!s.active) continue;
      team.push_back(tp::PeerFromOutput(s.prev));
      rows.push_back(io::NavigationRow(k * scenario_.navigation.sample_time_s, team.back(),
                                       Vec2(s.prev.centre_x_m, s.prev.centre_y_m),
                                       s.prev.zone_phase));
    }
    recorder_->AddSample(k, rows, team);
  }

  /// A robot's sample as the simulator sees it: pose at t_k, navigation state
  /// and centre at t_k (previous output), tracking of this step.
  MemberSample ToSample(const RobotSlot& s) const {
    return tp::SampleFromOutputs(s.robot_id, s.pose, s.prev, s.now);
  }

  /// The simulator's zone and mode events, from consecutive outputs.
  void ZoneAndModeEvents(long long k, const RobotSlot& s) {
    events_.clear();
    tp::AppendOutputEvents(scenario_.navigation, robots_kind(), k, s.robot_id, s.prev, s.now,
                           events_);
    for (const TeamEvent& e : events_) recorder_->AddEvent(e);
  }

  void PublishTick(long long k) {
    for (size_t i = 0; i < slots_.size(); ++i) {
      const RobotSlot& s = slots_[i];
      poses_[i] = {s.robot_id,       s.active,     s.pose.x_m,        s.pose.y_m,
                   s.pose.theta_rad, s.pose.v_mps, s.pose.omega_radps};
    }
    formation_msgs_WorldTick tick{};
    tick.step = k;
    tick.time_s = k * scenario_.navigation.sample_time_s;
    tick.robots._maximum = static_cast<uint32_t>(poses_.size());
    tick.robots._length = static_cast<uint32_t>(poses_.size());
    tick.robots._buffer = poses_.data();
    tick.robots._release = false;
    tick_writer_.Write(tick);
    last_tick_ = tick;  // points into poses_, which stays as it is until the next tick
  }

  bool AllAnswered() const {
    for (const RobotSlot& s : slots_) {
      if (s.active && !s.has_output) return false;
    }
    return true;
  }

  /// Real time: takes what arrives until the deadline; robots that miss it
  /// keep their last torques and are counted late.
  void CollectUntil(long long k, Clock::time_point deadline) {
    dds_attach_t triggered[4];
    while (true) {
      Drain(k);
      DropLapsedOwners(k);
      if (AllAnswered()) break;
      if (signals_->Requested()) throw Interrupted();
      const auto left = deadline - Clock::now();
      if (left <= Clock::duration::zero()) break;
      waitset_.Wait(triggered, std::chrono::duration_cast<tp::Duration>(left));
    }
    for (RobotSlot& s : slots_) {
      if (s.active && !s.has_output) {
        ++s.late_samples;
        s.now = s.prev;  // hold the last command
        s.has_output = true;
      }
    }
    std::this_thread::sleep_until(deadline);
  }

  /// Takes every pending output: current ones are kept, stale or malformed
  /// ones counted, lost writers end their robot.
  void Drain(long long k) {
    output_reader_.Take([&](const formation_msgs_RobotOutput& out, const dds_sample_info_t& info) {
      heard_at_ = Clock::now();
      auto it = index_.find(out.robot_id);
      if (it == index_.end()) {
        rejections_.Count(std::string(tp::kRobotOutputTopic), tp::kUnknownRobot);
        return;
      }
      RobotSlot& s = slots_[it->second];
      const Source from = SourceOf(info, s.robot_id);
      if (!info.valid_data) {
        // A dispose or lost writer: only the robot's own counts (an outsider
        // can dispose any instance). A writer that is gone cannot be looked
        // up: that is the robot's own, crashed or exited.
        if (from == Source::kOther) {
          rejections_.Count(std::string(tp::kRobotOutputTopic), tp::kImpostor,
                            "dispose of robot " + std::to_string(s.robot_id));
          output_filter_.Deny(info.publication_handle);
        } else if (!tp::IsAlive(info) && s.active) {
          // A robot that has answered this step may leave before the others
          // did (e.g. after its last sample, while another robot's output is
          // still being retransmitted): it leaves after this step.
          if (s.has_output) {
            s.leaves_after_step = true;
          } else {
            RobotLost(k, s);
          }
        }
        return;
      }
      if (const std::string why = tp::CheckRobotOutput(out); !why.empty()) {
        ++s.rejected_samples;
        rejections_.Count(std::string(tp::kRobotOutputTopic), why);
        return;
      }
      if (from != Source::kOwner) {
        // Identified: every later sample of this writer is dropped before it
        // takes a place in the history. Counted by what is wrong with it.
        const char* why = out.step < k   ? tp::kStepFromPast
                          : out.step > k ? tp::kStepFromFuture
                                         : tp::kImpostor;
        rejections_.Count(std::string(tp::kRobotOutputTopic), why,
                          "robot " + std::to_string(s.robot_id));
        if (from == Source::kOther) output_filter_.Deny(info.publication_handle);
        return;
      }
      s.last_heard = Clock::now();
      if (out.step == k) {
        if (!s.has_output) s.now = out;  // a robot may repeat its output (see robot_node)
        s.has_output = true;
      } else if (out.step < k) {
        if (options_.realtime) ++s.late_samples;  // lockstep: a repeat, not late
      } else {
        ++s.rejected_samples;  // from the future: not ours to use
        rejections_.Count(std::string(tp::kRobotOutputTopic), tp::kStepFromFuture,
                          "robot " + std::to_string(s.robot_id));
      }
    });
  }

  enum class Source { kOwner, kOther, kUnknown };
  /// Who wrote a sample for robot `robot_id`: the process that announced
  /// itself as that robot, another one, or a writer no longer matched.
  Source SourceOf(const dds_sample_info_t& info, int robot_id) {
    const std::optional<tp::ParticipantKey> key =
        directory_.Lookup(output_reader_.Handle(), info.publication_handle);
    if (!key) return Source::kUnknown;
    const std::optional<tp::ParticipantKey> owner =
        barrier_.Owner(tp::Barrier::RobotNodeName(robot_id));
    return owner && *owner == *key ? Source::kOwner : Source::kOther;
  }

  /// A robot's own writer whose liveliness lapsed while another writer
  /// (a restarted process with the same id, refused as an impostor) keeps
  /// the instance alive: the instance never goes not-alive, so the lapse is
  /// taken from the reader's liveliness status (its last changed writer).
  void DropLapsedOwners(long long k) {
    const dds_liveliness_changed_status_t status = output_reader_.Liveliness();
    if (status.not_alive_count_change <= 0 && status.alive_count_change >= 0) return;
    const auto key = directory_.Lookup(output_reader_.Handle(), status.last_publication_handle);
    if (!key) return;  // never seen: not a robot's own writer we heard from
    for (RobotSlot& s : slots_) {
      if (!s.active) continue;
      const auto owner = barrier_.Owner(tp::Barrier::RobotNodeName(s.robot_id));
      if (!owner || *owner != *key) continue;
      if (s.has_output) {
        s.leaves_after_step = true;
      } else {
        RobotLost(k, s);
      }
    }
  }

  void RobotLost(long long k, RobotSlot& s) {
    s.active = false;
    s.has_output = false;
    s.pose.v_mps = 0.0;
    s.pose.omega_radps = 0.0;
    const double latency_s =
        s.last_heard == Clock::time_point{}
            ? 0.0
            : std::chrono::duration<double>(Clock::now() - s.last_heard).count();
    lost_.push_back({s.robot_id, k, latency_s});
    recorder_->AddEvent(k * scenario_.navigation.sample_time_s, s.robot_id, "robot_left",
                        "liveliness lost after " + std::to_string(latency_s) + " s");
    spdlog::warn("robot {} lost at sample {} (no live writer; {:.3f} s after its last output)",
                 s.robot_id, k, latency_s);
  }

  void AddDdsMetrics(io::RunRecorder& recorder) const {
    std::string robots = "[";
    for (const RobotSlot& s : slots_) {
      if (robots.size() > 1) robots += ", ";
      robots += "{\"robot_id\": " + std::to_string(s.robot_id) +
                ", \"late_samples\": " + std::to_string(s.late_samples) +
                ", \"rejected_samples\": " + std::to_string(s.rejected_samples) + "}";
    }
    robots += "]";
    std::string lost = "[";
    for (const Lost& l : lost_) {
      if (lost.size() > 1) lost += ", ";
      lost += "{\"robot_id\": " + std::to_string(l.robot_id) +
              ", \"sample\": " + std::to_string(l.step) +
              ", \"detection_latency_s\": " + std::to_string(l.latency_s) + "}";
    }
    lost += "]";
    recorder.AddMetrics(
        "dds",
        "{\"clock\": \"" + std::string(options_.realtime ? "realtime" : "lockstep") +
            "\", \"robots\": " + robots + ", \"lost\": " + lost + ", \"unknown_robot_samples\": " +
            std::to_string(unknown_samples_ +
                           rejections_.Get(std::string(tp::kRobotOutputTopic), tp::kUnknownRobot)) +
            ", \"rejections\": " + rejections_.Json() + "}");
  }

  struct Lost {
    int robot_id;
    long long step;
    double latency_s;
  };

  const Scenario& scenario_;
  std::vector<TeamEvent> events_;  ///< reused by ZoneAndModeEvents
  const WorldOptions& options_;
  const tp::ShutdownSignals* signals_ = nullptr;
  tp::Participant participant_;
  tp::RejectionLog rejections_;  // before the filter and the barrier that count into it
  tp::SampleFilter<formation_msgs_RobotOutput>
      output_filter_;  // before the topic it is installed on
  tp::WriterDirectory directory_;
  tp::Topic<formation_msgs_WorldTick> tick_topic_;
  tp::Topic<formation_msgs_RobotOutput> output_topic_;
  tp::Topic<formation_msgs_ObstacleSet> obstacle_topic_;
  tp::Writer<formation_msgs_WorldTick> tick_writer_;
  tp::Reader<formation_msgs_RobotOutput> output_reader_;
  tp::Writer<formation_msgs_ObstacleSet> obstacle_writer_;
  tp::ReadCondition output_condition_;
  tp::GuardCondition shutdown_guard_;
  tp::GuardCondition wake_;  ///< set by the listener when the run has ended or failed
  tp::WaitSet waitset_;
  tp::Barrier barrier_;
  std::vector<RobotSlot> slots_;
  std::map<int, size_t> index_;
  std::vector<formation_msgs_RobotPose> poses_;
  formation_msgs_WorldTick last_tick_{};
  std::vector<Lost> lost_;
  long long unknown_samples_ = 0;
  io::RunRecorder* recorder_ = nullptr;
  long long steady_from_step_ = 0;    ///< first step of the steady part of the timing
  Clock::time_point steady_start_{};  ///< when its tick was about to be published
  Clock::time_point pace_start_{};    ///< --pace: wall time of tick 0
  // The run's state (RunSamples); in lockstep guarded by mutex_, shared by
  // the listener and RunLockstep.
  std::mutex mutex_;
  std::exception_ptr error_;  ///< what the listener's Pump threw
  bool done_ = false;         ///< every sample recorded
  long long k_ = 0;           ///< the sample being collected (lockstep)
  Clock::time_point step_started_{}, last_repeat_{};
  Clock::time_point heard_at_{};  ///< when the last output (or loss) was taken
  ScheduleSteps schedule_;
  std::optional<TrackingMetrics> tracking_;
  std::vector<io::TrajectoryRow> rows_;
  std::vector<PeerState> team_;
  std::vector<Vec2> positions_;
};

}  // namespace

int main(int argc, char** argv) {
  tp::ShutdownSignals signals;  // first: DDS threads inherit the blocked mask
  WorldOptions options;
  CLI::App app{
      "world_node: the world of a multi-process formation run. Owns the obstacles and the\n"
      "robots' true states, integrates their dynamics, paces the run and writes the run\n"
      "directory. Start it with planner_node and one robot_node per robot (run_scenario.sh)."};
  app.add_option("scenario", options.scenario_path, "scenario YAML file")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("-o,--out", options.out_dir,
                 "run directory to write (default: runs/<scenario name>)");
  CLI::Option* realtime =
      app.add_flag("--realtime", options.realtime,
                   "pace by the wall clock at the sample time (default: lockstep, deterministic)");
  app.add_option("--pace", options.pace,
                 "lockstep, but sim time never runs ahead of X times the wall clock (1: real "
                 "time, still deterministic; default: as fast as the robots answer)")
      ->check(CLI::PositiveNumber)
      ->excludes(realtime);
  app.add_flag("--no-plots", options.no_plots, "do not make the PNG plots");
  app.add_flag("--check", options.check,
               "only validate the scenario (exit 0, or 2 with FILE:LINE:COLUMN: KEY: problem)");
  app.add_flag("--list-robots", options.list_robots,
               "only validate the scenario and print its robot ids, one per line (for scripts)");
  app.add_option(
         "--step-timeout", options.step_timeout_s,
         "lockstep: fail if a live robot does not answer within this many seconds (0: 20 leases)")
      ->check(CLI::NonNegativeNumber);
  tp::AddNodeOptions(app, options.node);
  CLI11_PARSE(app, argc, argv);
  tp::SetUpLogging("world", options.node.log_level);
  try {
    const Scenario scenario = io::LoadScenario(options.scenario_path);
    if (options.check || options.list_robots) {
      spdlog::debug("{}: valid scenario", options.scenario_path);
      for (const RobotSpec& r : scenario.robots) {
        if (options.list_robots) std::printf("%d\n", r.id);
      }
      return 0;
    }
    tp::ConfigureTransport(options.node, static_cast<int>(scenario.robots.size()));
    World world(scenario, options);
    const tp::ScopedWatch watch(signals, world.shutdown_guard());
    return world.Run(signals);
  } catch (const io::ScenarioError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const World::Interrupted& e) {
    spdlog::warn("{}: stopping", e.what());
    return 130;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
