// formation_sim: the single-process simulator. Runs a whole team on the core
// library with the information flow of the multi-process system and writes
// a run directory (docs/run_directory.md).
#include <CLI/CLI.hpp>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <string>
#include <unistd.h>

#include "formation/team.hpp"
#include "formation_io/run_recorder.hpp"
#include "formation_io/scenario_file.hpp"

namespace {

struct SimOptions {
  std::string scenario_path;  ///< scenario YAML file
  std::string out_dir;        ///< run directory; default runs/<scenario name>
  bool no_plots = false;      ///< skip the plots even if the scenario asks for them
  bool quiet = false;         ///< no progress or summary on stderr/stdout
  std::string plotter;        ///< plotting command; default: the project's tools/plot_run.py
};

std::string DefaultPlotter() {
  if (const char* env = std::getenv("FORMATION_PLOTTER")) return env;
  const std::filesystem::path script = std::filesystem::path(FORMATION_SOURCE_DIR) / "tools/plot_run.py";
  if (std::filesystem::exists(script)) return "/usr/bin/python3 '" + script.string() + "'";
  return "";
}

formation::io::TrajectoryRow NavigationRow(double t_s, const formation::TeamMember& m,
                                           size_t n_obstacles) {
  formation::io::TrajectoryRow row;
  row.time_s = t_s;
  row.robot_id = m.robot_id;
  row.nav_p_m = m.agent.p_m;
  row.nav_v_mps = m.agent.v_mps;
  row.centre_p_m = m.centre.p_m;
  for (size_t j = 0; j < n_obstacles; ++j) {
    row.zone_phase = std::max(row.zone_phase, static_cast<int>(m.agent.contacts[j].phase));
  }
  return row;
}

const char* EventName(formation::TeamEvent::Kind kind) {
  switch (kind) {
    case formation::TeamEvent::Kind::kRobotLeft: return "robot_left";
    case formation::TeamEvent::Kind::kZoneEntered: return "zone_entered";
    case formation::TeamEvent::Kind::kZoneLeft: return "zone_left";
  }
  return "?";
}

int Run(const SimOptions& options) {
  using namespace formation;
  const Scenario scenario = io::LoadScenario(options.scenario_path);
  if (scenario.kind != ScenarioKind::kNavigation) {
    throw io::ScenarioError(options.scenario_path + ": kind '" + io::KindName(scenario.kind) +
                            "' is not supported by this build of formation_sim yet");
  }
  const std::string out = options.out_dir.empty() ? "runs/" + scenario.name : options.out_dir;
  io::RunRecorder recorder(scenario, options.scenario_path, out);

  const auto wall_start = std::chrono::steady_clock::now();
  const bool show_progress = !options.quiet && isatty(STDERR_FILENO);
  const long long steps = scenario.StepCount();
  const double dt = scenario.navigation.sample_time_s;
  const size_t n_obstacles = scenario.navigation.obstacles.size();

  TeamState state = MakeTeamState(scenario);
  std::vector<TeamEvent> events;
  std::vector<io::TrajectoryRow> rows;
  rows.reserve(state.members.size());
  auto record = [&] {
    rows.clear();
    for (const TeamMember& m : state.members) {
      if (m.active) rows.push_back(NavigationRow(state.step * dt, m, n_obstacles));
    }
    recorder.AddSample(state.step, rows, state.exchange);
  };

  record();
  long long next_progress = steps / 10;
  while (state.step < steps) {
    StepTeam(scenario, state, events);
    for (const TeamEvent& e : events) {
      const std::string detail =
          e.kind == TeamEvent::Kind::kRobotLeft ? "scheduled" : "obstacle " + std::to_string(e.obstacle_id);
      recorder.AddEvent(e.step * dt, e.robot_id, EventName(e.kind), detail);
    }
    record();
    if (show_progress && state.step >= next_progress) {
      std::cerr << "\r" << scenario.name << ": " << (100 * state.step / steps) << " %" << std::flush;
      next_progress += steps / 10;
    }
  }
  if (show_progress) std::cerr << "\r" << scenario.name << ": 100 %\n";
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  recorder.AddMetrics("timing", "{\"wall_s\": " + std::to_string(wall_s) +
                                    ", \"real_time_factor\": " +
                                    std::to_string(scenario.duration_s / std::max(wall_s, 1e-9)) + "}");
  recorder.Finish(options.no_plots ? "" : (options.plotter.empty() ? DefaultPlotter() : options.plotter));
  if (!options.quiet) {
    std::cout << "run complete: " << out << " (" << steps << " samples, " << wall_s << " s wall)\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  SimOptions options;
  CLI::App app{
      "formation_sim: runs a scenario of the formation-control framework in one process\n"
      "and writes a run directory (trajectory.csv, events.csv, metrics.json, plots/)."};
  app.add_option("scenario", options.scenario_path, "scenario YAML file (see scenarios/)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("-o,--out", options.out_dir, "run directory to write (default: runs/<scenario name>)");
  app.add_flag("--no-plots", options.no_plots, "do not make the PNG plots");
  app.add_flag("-q,--quiet", options.quiet, "print nothing but errors");
  app.add_option("--plotter", options.plotter,
                 "command that makes plots, given the run directory (default: tools/plot_run.py)");
  CLI11_PARSE(app, argc, argv);
  try {
    return Run(options);
  } catch (const formation::io::ScenarioError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
