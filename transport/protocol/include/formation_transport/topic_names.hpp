// The project's topic names and node names, in one place (no DDS here: the
// node logic and its rules, nodes/topic_rules.hpp, name them without a
// participant).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace formation::transport {

inline constexpr std::string_view kWorldTickTopic = "formation/world_tick";
inline constexpr std::string_view kRobotOutputTopic = "formation/robot_output";
inline constexpr std::string_view kObstaclesTopic = "formation/obstacles";
inline constexpr std::string_view kMissionTopic = "formation/mission";
inline constexpr std::string_view kReadyTopic = "formation/ready";
inline constexpr std::string_view kRobotFailureTopic = "formation/robot_failure";
/// The run's pause, step and pace (run_control_topic.hpp): bridge -> world.
inline constexpr std::string_view kRunControlTopic = "formation/run_control";

/// The node names the start-up barrier binds (Barrier): the world, the
/// planner, and "robot_<id>" (RobotNodeName).
inline constexpr std::string_view kWorldNode = "world";
inline constexpr std::string_view kPlannerNode = "planner";
/// The live-view bridge (formation_spy serve), the only writer of run control.
inline constexpr std::string_view kBridgeNode = "bridge";
inline std::string RobotNodeName(std::int32_t robot_id) {
  return "robot_" + std::to_string(robot_id);
}

}  // namespace formation::transport
