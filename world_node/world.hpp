// The world of a multi-process run, wired to DDS: the start-up handshake,
// the lockstep (or real-time) loop around nodes::LockstepCollector, and the
// run directory through io::RunRecorder.
#pragma once

#include <string>

#include "formation/scenario.hpp"
#include "formation_runtime/node_runtime.hpp"

namespace formation::world {

struct WorldOptions {
  std::string scenario_path;  ///< scenario YAML file
  std::string out_dir;        ///< run directory (default runs/<name>)
  std::string exchange;       ///< --exchange: direct or relay ("": the scenario's)
  bool realtime = false;      ///< pace by the wall clock instead of lockstep
  double pace = 0;            ///< lockstep: sim time never ahead of pace x wall time; 0 = unpaced
  bool no_plots = false;      ///< skip the plots
  bool check = false;         ///< only validate the scenario
  bool list_robots = false;   ///< only validate and print the robot ids, one per line
  double step_timeout_s =
      0;  ///< lockstep: give up on a silent live robot after this [s]; 0 = 20 leases
  runtime::NodeOptions node;
};

/// Runs the world until the last sample is recorded; returns the exit code
/// (throws on failure: the ladder in main turns it into one).
int RunWorld(const Scenario& scenario, const WorldOptions& options,
             runtime::ShutdownSignals& signals);

}  // namespace formation::world
