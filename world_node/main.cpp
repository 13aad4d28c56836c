// world_node: the world of a multi-process run. It owns the obstacles and
// every robot's true state, integrates the differential-drive dynamics from
// the robots' torques, paces the run (lockstep or real time), and writes the
// run directory with the same recorder as the single-process simulator.
// The protocol is in world.cpp, its logic in nodes/ (LockstepCollector).
#include <cstdio>

#include "formation_io/command_line.hpp"
#include "formation_io/scenario_file.hpp"
#include "world.hpp"
#ifdef FORMATION_WITH_PYTHON
#include "python_law.hpp"
#endif

int main(int argc, char** argv) {
  using namespace formation;
  namespace runtime = formation::runtime;
  runtime::ShutdownSignals signals;  // first: DDS threads inherit the blocked mask
  world::WorldOptions options;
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
  app.add_option("--exchange", options.exchange,
                 "how robots get their peers' states, over the scenario's network.exchange: "
                 "direct (each reads the others' robot_output) or relay (the world relays the "
                 "states of step k-1 in tick k; lockstep only)")
      ->check(CLI::IsMember({"direct", "relay"}));
  app.add_flag("--no-plots", options.no_plots, "do not make the PNG plots");
  app.add_flag("--check", options.check,
               "only validate the scenario (exit 0, or 2 with FILE:LINE:COLUMN: KEY: problem)");
  app.add_flag("--list-robots", options.list_robots,
               "only validate the scenario and print its robot ids, one per line (for scripts)");
  app.add_option(
         "--step-timeout", options.step_timeout_s,
         "lockstep: fail if a live robot does not answer within this many seconds (0: 20 leases)")
      ->check(CLI::NonNegativeNumber);
  runtime::AddNodeOptions(app, options.node);
  if (const auto exit_code = formation::io::ParseCommandLine(app, argc, argv)) return *exit_code;
  runtime::SetUpLogging("world", options.node.log_level);
#ifdef FORMATION_WITH_PYTHON
  // The scenario is checked here as in every robot: a Python law's params
  // against its class (the interpreter starts only for such a law).
  formation::python::RegisterPythonLaws();
#endif
  return runtime::RunWithExitCodes<io::ScenarioError>([&] {
    Scenario scenario = io::LoadScenario(options.scenario_path);
    io::ApplyExchange(scenario, options.exchange, options.realtime);
    if (options.check || options.list_robots) {
      spdlog::debug("{}: valid scenario", options.scenario_path);
      for (const RobotSpec& r : scenario.robots) {
        if (options.list_robots) std::printf("%d\n", r.id);
      }
      return 0;
    }
    runtime::ConfigureTransport(options.node, static_cast<int>(scenario.robots.size()));
    return world::RunWorld(scenario, options, signals);
  });
}
