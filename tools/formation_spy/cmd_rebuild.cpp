// formation_spy rebuild: a run directory from a recording.
//
// Replays, offline, what world_node does with the samples it receives
// (world_node.cpp, World::RunSamples): the world's ticks give the true poses
// and who was active, the robots' outputs give the rest. Navigation runs:
// sample k holds the outputs of step k-1 (the initial state for k = 0).
// Robot runs: sample k combines tick k's poses, the outputs of step k-1
// (navigation state and centre at t_k) and of step k (reference, tracking,
// torques). Keep in step with world_node.cpp.
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>

#include "codec.hpp"
#include "commands.hpp"
#include "formation/team.hpp"
#include "formation_io/run_recorder.hpp"
#include "formation_io/scenario_file.hpp"
#include "formation_transport/convert.hpp"
#include "formation_transport/topics.hpp"
#include "recording.hpp"

namespace formation::spy {
namespace tp = formation::transport;
namespace fs = std::filesystem;

void AddRebuildOptions(CLI::App& app, RebuildOptions& o) {
  app.add_option("recording", o.recording,
                 "recording directory or MCAP file (formation_spy record, convert)")
      ->required()
      ->check(CLI::ExistingPath);
  app.add_option("--scenario", o.scenario, "the scenario file of the recorded run")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", o.out, "run directory to write (docs/run_directory.md)")->required();
  app.add_flag("--no-plots", o.no_plots, "do not make the PNG plots");
  app.add_flag("--realtime", o.realtime,
               "the run was real time: a robot output missing from the recording is held (the "
               "world's last command), as the world does with late outputs, instead of an error. "
               "Only lockstep runs rebuild exactly (a real-time world drops outputs that arrive "
               "late, which the recording cannot tell)");
}

namespace {

std::string DefaultPlotter() {
  if (const char* env = std::getenv("FORMATION_PLOTTER")) return env;
  const fs::path script = fs::path(FORMATION_SOURCE_DIR) / "tools/plot_run.py";
  if (fs::exists(script)) return "/usr/bin/python3 '" + script.string() + "'";
  return "";
}

struct Slot {
  int robot_id = 0;
  bool active = true;
  RobotState pose;
  bool has_output = false;
  formation_msgs_RobotOutput now{};
  formation_msgs_RobotOutput prev{};
};

struct Tick {
  double time_s = 0;
  std::map<int, formation_msgs_RobotPose> robots;
};

class Rebuilder {
 public:
  Rebuilder(const Scenario& scenario, const RebuildOptions& o) : scenario_(scenario), o_(o) {}

  void Load() {
    RecordingReader recording(o_.recording);  // a directory or an MCAP file
    index_ = recording.index();
    for (const RecordedSample& s : recording.Samples(std::string(tp::kWorldTickTopic))) {
      if (!s.valid) continue;
      Owned<formation_msgs_WorldTick> t;
      try {
        FromJson(s.data, t);
      } catch (const std::exception& e) {
        throw SpyError(kFailure, "world tick in the recording: " + std::string(e.what()));
      }
      Tick& tick = ticks_[t.sample.step];
      tick.time_s = t.sample.time_s;
      tick.robots.clear();
      for (const formation_msgs_RobotPose& p : t.robots) tick.robots[p.robot_id] = p;
    }
    for (const RecordedSample& s : recording.Samples(std::string(tp::kRobotOutputTopic))) {
      if (!s.valid) continue;
      Owned<formation_msgs_RobotOutput> out;
      try {
        FromJson(s.data, out);
      } catch (const std::exception& e) {
        throw SpyError(kFailure, "robot output in the recording: " + std::string(e.what()));
      }
      ++output_count_;
      if (!tp::CheckRobotOutput(out.sample).empty()) continue;  // the world rejects these too
      outputs_[{out.sample.robot_id, out.sample.step}] =
          out.sample;  // the latest wins, as in the world
    }
    CheckAgainstScenario();
  }

  void Run() {
    const double dt = scenario_.navigation.sample_time_s;
    const long long steps = scenario_.StepCount();
    const ScheduleSteps schedule = ToSteps(scenario_.schedule, dt);
    for (const RobotSpec& r : scenario_.robots) {
      Slot slot;
      slot.robot_id = r.id;
      slot.pose.x_m = r.position_m.x();
      slot.pose.y_m = r.position_m.y();
      slot.pose.theta_rad = r.heading_rad;
      slot.prev = tp::MakeRobotOutput(r.id, -1, 0.0, MakeAgentState(r.position_m),
                                      scenario_.centre_initial, scenario_.navigation, nullptr);
      slots_.push_back(slot);
    }
    io::RunRecorder recorder(scenario_, o_.scenario, o_.out);
    recorder_ = &recorder;
    try {
      std::vector<int> ids;
      for (const Slot& s : slots_) ids.push_back(s.robot_id);
      TrackingMetrics tracking(ids);
      std::vector<io::TrajectoryRow> rows;
      std::vector<PeerState> team;
      std::vector<Vec2> positions;
      if (!robots_kind()) RecordNavigationSample(0, rows, team);
      for (long long k = 0; k < steps; ++k) {
        // Stage 1: scheduled faults, before the tick (as the world).
        for (const FaultSpec& fault : scenario_.faults) {
          if (FaultStep(fault, dt) != k) continue;
          Slot& s = SlotOf(fault.robot_id);
          if (!s.active) continue;
          s.active = false;
          recorder.AddEvent(k * dt, s.robot_id, "robot_left", "scheduled");
        }
        // Stage 2: the tick's true poses.
        const Tick& tick = ticks_.at(k);
        for (Slot& s : slots_) {
          auto it = tick.robots.find(s.robot_id);
          if (it == tick.robots.end()) continue;
          const formation_msgs_RobotPose& p = it->second;
          if (s.active && !p.active) {
            throw SpyError(
                kFailure,
                "world tick " + std::to_string(k) + " shows robot " + std::to_string(s.robot_id) +
                    " inactive, but neither the scenario nor the recorded outputs say why "
                    "(a different scenario?)");
          }
          s.pose.x_m = p.x_m;
          s.pose.y_m = p.y_m;
          s.pose.theta_rad = p.theta_rad;
          s.pose.v_mps = p.v_mps;
          s.pose.omega_radps = p.omega_radps;
        }
        // Stage 3: the outputs of step k.
        Collect(k, steps);
        // Stage 4: record.
        if (robots_kind()) {
          rows.clear();
          team.clear();
          positions.clear();
          const bool batch_end = scenario_.kind == ScenarioKind::kIntegrated &&
                                 LocateStep(schedule, k + 1).j == 0 &&
                                 LocateStep(schedule, k + 1).batch >= 0;
          bool batch_logged = false;
          for (Slot& s : slots_) {
            if (!s.active || !s.has_output) continue;
            ZoneAndModeEvents(k, s);
            if (s.now.batch_started && !batch_logged) {
              recorder.AddEvent(k * dt, -1, "batch_start", "");
              batch_logged = true;
            }
            const MemberSample sample = ToSample(s);
            rows.push_back(io::RobotRow(k * dt, sample));
            team.push_back(sample.nav);
            positions.push_back(Vec2(s.pose.x_m, s.pose.y_m));
            tracking.Add(s.robot_id, s.pose, sample.out.reference, sample.out.tracking,
                         scenario_.robot, dt, batch_end);
          }
          tracking.AddTeam(positions, scenario_.navigation.obstacles);
          recorder.AddSample(k, rows, team);
        } else {
          for (Slot& s : slots_) {
            if (s.active && s.has_output) ZoneAndModeEvents(k, s);
          }
        }
        // Stage 6: this step's outputs become the exchange of the next.
        for (Slot& s : slots_) {
          if (s.has_output) s.prev = s.now;
          s.has_output = false;
        }
        if (!robots_kind()) RecordNavigationSample(k + 1, rows, team);
      }
      if (robots_kind()) recorder.AddTrackingMetrics(tracking);
      Json meta;
      meta["recording"] = fs::absolute(o_.recording).string();
      meta["recording_start_time"] = index_.value("start_time", "");
      meta["clock"] = o_.realtime ? "realtime" : "lockstep";
      meta["ticks"] = static_cast<long long>(ticks_.size());
      meta["robot_outputs"] = output_count_;
      meta["held_outputs"] = held_;
      meta["lost_robots"] = lost_;
      recorder.AddMetrics("rebuild", meta.dump());
    } catch (const std::exception& e) {
      recorder.Fail(e.what());
      throw;
    }
    recorder.Finish(o_.no_plots ? "" : DefaultPlotter());
  }

 private:
  bool robots_kind() const { return scenario_.kind != ScenarioKind::kNavigation; }

  Slot& SlotOf(int robot_id) {
    for (Slot& s : slots_) {
      if (s.robot_id == robot_id) return s;
    }
    throw SpyError(kFailure, "no robot " + std::to_string(robot_id) + " in the scenario");
  }

  bool FaultAt(int robot_id, long long k) const {
    for (const FaultSpec& f : scenario_.faults) {
      if (f.robot_id == robot_id && FaultStep(f, scenario_.navigation.sample_time_s) == k)
        return true;
    }
    return false;
  }

  void CheckAgainstScenario() {
    const long long steps = scenario_.StepCount();
    const double dt = scenario_.navigation.sample_time_s;
    std::set<int> ids;
    for (const RobotSpec& r : scenario_.robots) ids.insert(r.id);
    if (ticks_.empty()) {
      throw SpyError(kFailure, o_.recording +
                                   ": no formation/world_tick samples (was the recording started "
                                   "after the run had ended, or on another domain?)");
    }
    for (long long k = 0; k < steps; ++k) {
      auto it = ticks_.find(k);
      if (it == ticks_.end()) {
        throw SpyError(kFailure,
                       o_.recording + ": no world tick for step " + std::to_string(k) + " (ticks " +
                           std::to_string(ticks_.begin()->first) + ".." +
                           std::to_string(ticks_.rbegin()->first) + " recorded, the scenario has " +
                           std::to_string(steps) +
                           "; start the recording before the run and stop it after its end, e.g. "
                           "with --until-done)");
      }
      if (it->second.time_s != k * dt) {
        throw SpyError(kFailure, "world tick " + std::to_string(k) + " has time " +
                                     std::to_string(it->second.time_s) +
                                     " s, the scenario's sample time gives " +
                                     std::to_string(k * dt) + " s: not a run of this scenario");
      }
      std::set<int> tick_ids;
      for (const auto& [id, pose] : it->second.robots) tick_ids.insert(id);
      if (tick_ids != ids) {
        throw SpyError(kFailure,
                       "world tick " + std::to_string(k) +
                           " has other robots than the scenario: not a run of this scenario");
      }
    }
  }

  /// What the world took as the outputs of step k (CollectAll / CollectUntil).
  void Collect(long long k, long long steps) {
    const auto next = ticks_.find(k + 1);
    for (Slot& s : slots_) {
      if (!s.active) continue;
      // The world dropped the robot during step k: tick k+1 shows it
      // inactive with no scheduled fault to explain it.
      const bool lost = next != ticks_.end() && k + 1 < steps &&
                        !next->second.robots.at(s.robot_id).active && !FaultAt(s.robot_id, k + 1);
      auto out = outputs_.find({s.robot_id, k});
      if (lost) {
        RobotLost(k, s);
      } else if (out != outputs_.end()) {
        s.now = out->second;
        s.has_output = true;
      } else if (o_.realtime) {
        s.now = s.prev;  // the world holds the last command
        s.has_output = true;
        ++held_;
      } else if (k + 1 == steps) {
        RobotLost(k, s);  // no later tick can tell; the world must have lost it
      } else {
        throw SpyError(kFailure,
                       "the recording has no robot_output of robot " + std::to_string(s.robot_id) +
                           " for step " + std::to_string(k) +
                           ", but the run went on with it (tick " + std::to_string(k + 1) +
                           " shows it active): the recorder missed samples, or the run was real "
                           "time (--realtime)");
      }
    }
  }

  void RobotLost(long long k, Slot& s) {
    s.active = false;
    s.has_output = false;
    s.pose.v_mps = 0.0;
    s.pose.omega_radps = 0.0;
    ++lost_;
    recorder_->AddEvent(k * scenario_.navigation.sample_time_s, s.robot_id, "robot_left",
                        "liveliness lost (rebuilt from a recording: detection latency unknown)");
  }

  void RecordNavigationSample(long long k, std::vector<io::TrajectoryRow>& rows,
                              std::vector<PeerState>& team) {
    rows.clear();
    team.clear();
    for (const Slot& s : slots_) {
      if (!s.active) continue;
      team.push_back(tp::PeerFromOutput(s.prev));
      rows.push_back(io::NavigationRow(k * scenario_.navigation.sample_time_s, team.back(),
                                       Vec2(s.prev.centre_x_m, s.prev.centre_y_m),
                                       s.prev.zone_phase));
    }
    recorder_->AddSample(k, rows, team);
  }

  MemberSample ToSample(const Slot& s) const {
    return tp::SampleFromOutputs(s.robot_id, s.pose, s.prev, s.now);
  }

  void ZoneAndModeEvents(long long k, const Slot& s) {
    events_.clear();
    tp::AppendOutputEvents(scenario_.navigation, robots_kind(), k, s.robot_id, s.prev, s.now,
                           events_);
    for (const TeamEvent& e : events_) recorder_->AddEvent(e);
  }

  const Scenario& scenario_;
  std::vector<TeamEvent> events_;  ///< reused by ZoneAndModeEvents
  const RebuildOptions& o_;
  Json index_;
  std::map<long long, Tick> ticks_;
  std::map<std::pair<int, long long>, formation_msgs_RobotOutput> outputs_;
  long long output_count_ = 0;
  long long held_ = 0;
  long long lost_ = 0;
  std::vector<Slot> slots_;
  io::RunRecorder* recorder_ = nullptr;
};

}  // namespace

int RunRebuild(const RebuildOptions& o) {
  Scenario scenario;
  try {
    scenario = io::LoadScenario(o.scenario);
  } catch (const io::ScenarioError& e) {
    throw SpyError(kUsage, e.what());
  }
  Rebuilder rebuilder(scenario, o);
  rebuilder.Load();
  rebuilder.Run();
  std::fprintf(stderr, "formation_spy rebuild: wrote %s\n", o.out.c_str());
  return kOk;
}

}  // namespace formation::spy
