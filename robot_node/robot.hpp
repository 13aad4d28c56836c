// One robot of a multi-process run, wired to DDS: the start-up handshake
// (mission, obstacles, matching by participant), and the loop that answers
// every tick around nodes::RobotExchange and nodes::RobotSoftware.
#pragma once

#include <string>

#include "formation/scenario.hpp"
#include "formation_runtime/node_runtime.hpp"

namespace formation::robot {

struct RobotOptions {
  std::string scenario_path;  ///< scenario YAML: this robot's own configuration
  int robot_id = -1;          ///< which robot of the scenario this process is
  std::string exchange;       ///< --exchange: direct or relay ("": the scenario's)
  bool realtime = false;      ///< use the latest peer data instead of waiting for the step's
  runtime::NodeOptions node;
};

/// Runs the robot until it has answered the last sample or left the
/// formation; returns the exit code (throws on failure).
int RunRobot(const Scenario& scenario, const RobotOptions& options,
             runtime::ShutdownSignals& signals);

}  // namespace formation::robot
