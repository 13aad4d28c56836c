// robot_node: one robot of a multi-process run. It holds the robot's
// on-board navigation and tracking layers and learns everything else from
// DDS: its own pose and the team's membership from the world's tick, its
// peers' navigation states from their outputs, the obstacles from the world
// and the mission from the planner. Per tick it runs the same step function
// as the single-process simulator and publishes its output. The protocol is
// in robot.cpp, its logic in nodes/ (RobotExchange, RobotSoftware).
#include "formation_io/command_line.hpp"
#include "formation_io/scenario_file.hpp"
#include "robot.hpp"
#ifdef FORMATION_WITH_PYTHON
#include "python_law.hpp"
#endif

int main(int argc, char** argv) {
  using namespace formation;
  namespace runtime = formation::runtime;
  runtime::ShutdownSignals signals;  // first: DDS threads inherit the blocked mask
  robot::RobotOptions options;
  CLI::App app{
      "robot_node: one robot of a multi-process formation run (navigation and tracking\n"
      "layers on board). Learns its pose, its peers, the obstacles and the mission from DDS."};
  app.add_option("scenario", options.scenario_path,
                 "scenario YAML file (this robot's configuration)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--id", options.robot_id, "robot id in the scenario")->required();
  app.add_flag("--realtime", options.realtime, "real-time clock mode: use the latest peer states");
  app.add_option("--exchange", options.exchange,
                 "how peer states arrive, over the scenario's network.exchange: direct (read every "
                 "peer's robot_output) or relay (from the world's tick; lockstep only)")
      ->check(CLI::IsMember({"direct", "relay"}));
  runtime::AddNodeOptions(app, options.node);
  if (const auto exit_code = formation::io::ParseCommandLine(app, argc, argv)) return *exit_code;
  runtime::SetUpLogging("robot_" + std::to_string(options.robot_id), options.node.log_level);
#ifdef FORMATION_WITH_PYTHON
  formation::python::RegisterPythonLaws();  // python:FILE.py:CLASS (laws, controllers)
#endif
  return runtime::RunWithExitCodes<io::ScenarioError>([&] {
    Scenario scenario = io::LoadScenario(options.scenario_path);
    io::ApplyExchange(scenario, options.exchange, options.realtime);
    runtime::ConfigureTransport(options.node, static_cast<int>(scenario.robots.size()));
    return robot::RunRobot(scenario, options, signals);
  });
}
