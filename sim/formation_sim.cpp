// formation_sim: the single-process simulator. Runs a whole team on the core
// library with the information flow of the multi-process system and writes
// a run directory (docs/run_directory.md).
#include <CLI/CLI.hpp>

#include <unistd.h>
#include <filesystem>
#include <iostream>
#include <string>

#include "formation_io/command_line.hpp"
#include "formation_io/run_directory.hpp"
#include "formation_io/run_recorder.hpp"
#include "formation_io/scenario_file.hpp"
#include "simulation.hpp"
#ifdef FORMATION_WITH_PYTHON
#include "python_law.hpp"
#endif

namespace {

struct SimOptions {
  std::string scenario_path;    ///< scenario YAML file
  std::string out_dir;          ///< run directory; default runs/<scenario file stem>
  bool force = false;           ///< replace an existing run directory
  bool print_scenario = false;  ///< print the merged scenario (extends: resolved) and exit
  bool no_plots = false;        ///< skip the plots even if the scenario asks for them
  bool quiet = false;           ///< no progress or summary on stderr/stdout
  std::string plotter;          ///< plotting command; default: the project's tools/plot_run.py
  int threads = 0;              ///< threads for large navigation teams (0: one per core)
  std::string simd = "best";    ///< instruction set of the team step's peer sums (same bits)
};

/// Prints a coarse progress line on a terminal.
class Progress {
 public:
  Progress(const std::string& name, long long total, bool enabled)
      : name_(name), total_(total), enabled_(enabled && total > 0) {}
  void Update(long long done) {
    if (!enabled_ || done < next_) return;
    std::cerr << "\r" << name_ << ": " << (100 * done / total_) << " %" << std::flush;
    next_ += std::max(total_ / 10, 1LL);
  }
  ~Progress() {
    if (enabled_) std::cerr << "\r" << name_ << ": 100 %\n";
  }

 private:
  std::string name_;
  long long total_, next_ = 0;
  bool enabled_;
};

int Run(const SimOptions& options) {
  using namespace formation;
  if (options.print_scenario) {
    std::cout << io::MergedScenarioText(options.scenario_path) << std::flush;
    io::LoadScenario(options.scenario_path);  // the merged result's errors, on stderr
    return 0;
  }
  Scenario scenario = io::LoadScenario(options.scenario_path);
  // The code path of the team step's peer sums, chosen here once (main has
  // checked the name); every choice gives the same bits.
  scenario.navigation.repulsion.instruction_set =
      ParseInstructionSet(options.simd).value_or(InstructionSet::kScalar);
  const std::string out = options.out_dir.empty()
                              ? io::DefaultRunDirectory(options.scenario_path).string()
                              : options.out_dir;
  io::PrepareOutputDirectory(out, options.force);
  io::RunRecorder recorder(scenario, options.scenario_path, out);

  double wall_s = 0.0;
  {
    Progress progress(scenario.name, scenario.StepCount(), !options.quiet && isatty(STDERR_FILENO));
    sim::SimulationOptions run_options;
    run_options.threads = options.threads;
    run_options.on_sample = [&progress](long long done) { progress.Update(done); };
    wall_s = sim::Simulate(scenario, recorder, run_options);
  }

  recorder.AddTiming(wall_s);
  recorder.Finish(
      options.no_plots ? "" : (options.plotter.empty() ? io::DefaultPlotter() : options.plotter));
  if (!options.quiet) {
    std::cout << "run complete: " << out << " (" << scenario.StepCount() << " samples, " << wall_s
              << " s wall)\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  SimOptions options;
  CLI::App app{
      "formation_sim: runs a scenario of the formation-control framework in one process\n"
      "and writes a run directory (trajectory.csv, events.csv, metrics.json, plots/).\n"
      "A scenario with a network.radio section runs the simulated radio channel (range,\n"
      "loss, latency; docs/radio.md): each robot steps on what it heard.\n"
      "The scenario's navigation.law and tracking.controller choose each robot's laws\n"
      "(paper, consensus; sliding_mode, backstepping; plugin:PATH:NAME;\n"
      "python:FILE.py:CLASS, docs/python.md): docs/extending.md."};
  app.add_option("scenario", options.scenario_path, "scenario YAML file (see scenarios/)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("-o,--out", options.out_dir,
                 "run directory to write (default: runs/<scenario file stem>); an existing one\n"
                 "is refused (exit 2) unless --force");
  app.add_flag("--force", options.force,
               "replace an existing run directory (when the new run ends)");
  app.add_flag("--print-scenario", options.print_scenario,
               "print the scenario with extends: resolved (the merged YAML) and exit: 0 if it\n"
               "is valid, 2 with its errors on stderr if not");
  app.add_flag("--no-plots", options.no_plots, "do not make the PNG plots");
  app.add_flag("-q,--quiet", options.quiet, "print nothing but errors");
  app.add_option("--plotter", options.plotter,
                 "command that makes plots, given the run directory (default: tools/plot_run.py)");
  app.add_option("--threads", options.threads,
                 "threads for navigation teams of 256 robots or more (default 0: one per core;\n"
                 "the trajectory is the same bits with any number)")
      ->check(CLI::Range(0, 256));
  app.add_option("--simd", options.simd,
                 "instruction set of the navigation team step: best (default: the best this CPU\n"
                 "runs), avx512, avx2, sse2 or scalar; the trajectory is the same bits with any")
      ->check([](const std::string& name) -> std::string {
        if (formation::ParseInstructionSet(name)) return "";
        return "not an instruction set this CPU runs (best, avx512, avx2, sse2, scalar): " + name;
      });
  if (const auto exit_code = formation::io::ParseCommandLine(app, argc, argv)) return *exit_code;
#ifdef FORMATION_WITH_PYTHON
  formation::python::RegisterPythonLaws();  // python:FILE.py:CLASS (laws, controllers)
#endif
  try {
    return Run(options);
  } catch (const formation::io::ScenarioError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const formation::io::OutputExists& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
