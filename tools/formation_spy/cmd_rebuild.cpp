// formation_spy rebuild: a run directory from a recording.
//
// Replays, offline, what world_node does with the samples it receives: the
// same nodes::LockstepCollector, fed from the recording instead of DDS. The
// world's ticks give the true poses and who was active, the robots' outputs
// give the rest; the recording is read first (Load), then stepped (Run).
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>

#include "codec.hpp"
#include "commands.hpp"
#include "formation/team.hpp"
#include "formation_io/run_directory.hpp"
#include "formation_io/run_recorder.hpp"
#include "formation_io/scenario_file.hpp"
#include "formation_nodes/lockstep_collector.hpp"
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
  app.add_option("--out", o.out,
                 "run directory to write (docs/run_directory.md); an existing one is refused\n"
                 "(exit 2) unless --force")
      ->required();
  app.add_flag("--force", o.force, "replace an existing run directory (when the rebuild ends)");
  app.add_flag("--no-plots", o.no_plots, "do not make the PNG plots");
  app.add_flag("--realtime", o.realtime,
               "the run was real time: a robot output missing from the recording is held (the "
               "world's last command), as the world does with late outputs, instead of an error. "
               "Only lockstep runs rebuild exactly (a real-time world drops outputs that arrive "
               "late, which the recording cannot tell)");
}

namespace {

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
      if (!tp::CheckRobotOutput(out.sample).ok()) continue;  // the world rejects these too
      outputs_[{out.sample.robot_id, out.sample.step}] =
          out.sample;  // the latest wins, as in the world
    }
    CheckAgainstScenario();
  }

  void Run() {
    const long long steps = scenario_.StepCount();
    // Poses come from the ticks: no dynamics to integrate.
    nodes::LockstepCollector collector(scenario_, {.realtime = o_.realtime, .integrate = false});
    collector_ = &collector;
    io::RunRecorder recorder(scenario_, o_.scenario, o_.out);
    try {
      nodes::StepRecord record;
      std::vector<TeamEvent> events;
      collector.InitialSample(record);
      if (record.has_navigation_sample) nodes::RecordStep(recorder, record);
      for (long long k = 0; k < steps; ++k) {
        // Stage 1: scheduled faults, before the tick (as the world).
        events.clear();
        collector.BeginStep(k, events);
        recorder.RecordEvents(events);
        // Stage 2: the tick's true poses.
        SetPoses(k);
        // Stage 3: the outputs of step k.
        Collect(k, steps, recorder);
        // Stages 4-6: record, and the outputs become the next exchange.
        collector.FinishStep(record, nodes::Clock::now());
        nodes::RecordStep(recorder, record);
      }
      Json meta;
      meta["recording"] = fs::absolute(o_.recording).string();
      meta["recording_start_time"] = index_.value("start_time", "");
      meta["clock"] = o_.realtime ? "realtime" : "lockstep";
      meta["ticks"] = static_cast<long long>(ticks_.size());
      meta["robot_outputs"] = output_count_;
      meta["held_outputs"] = held_;
      meta["lost_robots"] = static_cast<long long>(collector.lost().size());
      recorder.AddMetrics("rebuild", meta);
    } catch (const std::exception& e) {
      recorder.Fail(e.what());
      throw;
    }
    recorder.Finish(o_.no_plots ? "" : io::DefaultPlotter());
  }

 private:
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

  /// Tick k's poses as the robots' true state (an inactive robot's too: the
  /// world publishes them frozen).
  void SetPoses(long long k) {
    const Tick& tick = ticks_.at(k);
    for (const nodes::RobotSlot& s : collector_->slots()) {
      auto it = tick.robots.find(s.robot_id);
      if (it == tick.robots.end()) continue;
      const formation_msgs_RobotPose& p = it->second;
      if (s.active && !p.active) {
        throw SpyError(kFailure,
                       "world tick " + std::to_string(k) + " shows robot " +
                           std::to_string(s.robot_id) +
                           " inactive, but neither the scenario nor the recorded outputs say why "
                           "(a different scenario?)");
      }
      collector_->SetPose(s.robot_id, {p.x_m, p.y_m, p.theta_rad, p.v_mps, p.omega_radps});
    }
  }

  /// What the world took as the outputs of step k.
  void Collect(long long k, long long steps, io::RunRecorder& recorder) {
    const auto next = ticks_.find(k + 1);
    for (const nodes::RobotSlot& s : collector_->slots()) {
      if (!s.active) continue;
      const int id = s.robot_id;
      // The world dropped the robot during step k: tick k+1 shows it
      // inactive with no scheduled fault to explain it.
      const bool lost = next != ticks_.end() && k + 1 < steps &&
                        !next->second.robots.at(id).active && !FaultAt(id, k + 1);
      auto out = outputs_.find({id, k});
      if (lost) {
        RobotLost(id, recorder);
      } else if (out != outputs_.end()) {
        collector_->Accept(out->second, nodes::Clock::now());
      } else if (o_.realtime) {
        if (collector_->Hold(id)) ++held_;  // the world holds the last command
      } else if (k + 1 == steps) {
        RobotLost(id, recorder);  // no later tick can tell; the world must have lost it
      } else {
        throw SpyError(kFailure,
                       "the recording has no robot_output of robot " + std::to_string(id) +
                           " for step " + std::to_string(k) +
                           ", but the run went on with it (tick " + std::to_string(k + 1) +
                           " shows it active): the recorder missed samples, or the run was real "
                           "time (--realtime)");
      }
    }
  }

  void RobotLost(int robot_id, io::RunRecorder& recorder) {
    const nodes::LostRobot lost = collector_->Lose(robot_id, nodes::Clock::now());
    recorder.AddEvent(lost.step * scenario_.navigation.sample_time_s, lost.robot_id, "robot_left",
                      "liveliness lost (rebuilt from a recording: detection latency unknown)");
  }

  const Scenario& scenario_;
  const RebuildOptions& o_;
  Json index_;
  std::map<long long, Tick> ticks_;
  std::map<std::pair<int, long long>, formation_msgs_RobotOutput> outputs_;
  long long output_count_ = 0;
  long long held_ = 0;
  nodes::LockstepCollector* collector_ = nullptr;  ///< Run's
};

}  // namespace

int RunRebuild(const RebuildOptions& o) {
  try {
    io::PrepareOutputDirectory(o.out, o.force);
  } catch (const io::OutputExists& e) {
    throw SpyError(kUsage, e.what());
  }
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
