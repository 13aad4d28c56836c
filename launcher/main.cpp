// formation_launch: the launcher of multi-process runs, and the one home of
// the DDS participant and port plan and of the DDS-domain lock.
//   formation_launch run SCENARIO [options]   what launch_scripts/run_scenario.sh runs
//   formation_launch plan SCENARIO [--hosts N] [--domain D]   the participant plan, as JSON
//   formation_launch port --domain D [--index I]   a participant's discovery port
//   formation_launch lock-domain [--first A] [--last B]   a free domain, locked (for scripts)
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "formation_io/command_line.hpp"
#include "formation_io/scenario_file.hpp"
#include "formation_launch/domain_lock.hpp"
#include "formation_launch/participant_plan.hpp"
#include "formation_launch/run_scenario.hpp"
#ifdef FORMATION_WITH_PYTHON
#include "python_law.hpp"
#endif

namespace {

using namespace formation::launch;

constexpr const char* kRunHelp =
    "Runs a scenario as a multi-process system: one world_node, one planner_node and one\n"
    "robot_node per robot, talking over Cyclone DDS on a private domain over loopback\n"
    "(docs/launcher.md). Builds nothing (see launch_scripts/build.sh).\n"
    "The run directory gets logs/ with one log per process and pids (name pid), written as\n"
    "the processes start, in DIR.logs/ while the run is going on. Ctrl-C (or any failure)\n"
    "stops exactly the processes this launcher started. A process killed by a signal is\n"
    "named with it (\"robot_2: killed by SIGSEGV\"); one whose signal dumps a core leaves it\n"
    "in the logs (core.NAME.PID) with gdb's backtrace appended to its log.\n"
    "Exit codes: the world's (0: a complete run; 1 if the run directory is not complete),\n"
    "2 for a bad option or scenario (nothing started), 124 after --timeout, 130 after\n"
    "SIGINT/SIGTERM. Environment: CYCLONEDDS_URI (default: a loopback-only configuration\n"
    "made by the nodes; with discovery hub or --netns, transport/config/launch.xml with each\n"
    "process's own index, peers and interface; a CYCLONEDDS_URI set by the caller is used as\n"
    "it is, then discovery auto is mesh, and hub and --netns refuse it).";

/// "--view" without a port after it is "--view=8765" (CLI11 would take the
/// next argument, e.g. the scenario, as its value).
std::vector<std::string> ViewDefault(int argc, char** argv) {
  std::vector<std::string> args(argv, argv + argc);
  for (std::size_t i = 1; i < args.size(); ++i) {
    if (args[i] != "--view") continue;
    const bool port_next = i + 1 < args.size() && !args[i + 1].empty() &&
                           args[i + 1].find_first_not_of("0123456789") == std::string::npos;
    if (!port_next) args[i] = "--view=8765";
  }
  return args;
}

/// lock-domain: prints the domain, then holds its lock (in a child of its
/// own) until whoever reads this program's standard output has closed it
/// (the shell that started it has ended).
int HoldDomain(int first, int last) {
  struct stat out_stat {};
  if (::fstat(STDOUT_FILENO, &out_stat) != 0 || !S_ISFIFO(out_stat.st_mode)) {
    std::cerr << "formation_launch lock-domain: standard output must be a pipe (it holds the lock "
                 "until the pipe's reader is gone)\n";
    return 2;
  }
  // Descriptors inherited from the shell (e.g. the pipe of another
  // lock-domain) would keep their other ends alive: close them.
  ::close_range(3, ~0U, 0);
  auto lock = DomainLock::TakeFree(first, last);
  if (!lock) {
    std::cerr << "formation_launch: no free DDS domain from " << first << " to " << last << "\n";
    return 1;
  }
  std::cout << lock->domain() << std::endl;
  // The holder is a child that the shell does not wait for: bash's `wait`
  // (without arguments) waits for a process substitution, which would then
  // never end. The lock's descriptor is shared with the child: the lock
  // stays while it lives.
  const pid_t holder = ::fork();
  if (holder < 0) {
    std::cerr << "formation_launch lock-domain: fork: " << std::strerror(errno) << "\n";
    return 1;
  }
  if (holder > 0) ::_exit(0);
  pollfd out{STDOUT_FILENO, 0, 0};  // POLLERR/POLLHUP: the pipe's reader is gone
  while (::poll(&out, 1, -1) >= 0 || errno == EINTR) {
    if (out.revents & (POLLERR | POLLHUP | POLLNVAL)) break;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "formation_launch: starts, watches and stops the processes of a multi-process run;\n"
      "the one home of the DDS participant/port plan and of the DDS-domain lock."};
  app.require_subcommand(1);

  RunOptions run;
  run.build_dir = FORMATION_BUILD_DIR;
  run.source_dir = FORMATION_SOURCE_DIR;
  CLI::App* run_cmd = app.add_subcommand(
      "run",
      "runs a scenario as a multi-process system (what launch_scripts/run_scenario.sh runs)");
  run_cmd->footer(kRunHelp);
  run_cmd->add_option("scenario", run.scenario, "scenario YAML file")->required();
  run_cmd->add_option("--out", run.out,
                      "run directory (default runs/<scenario file stem> in the source tree)");
  run_cmd->add_flag("--force", run.force,
                    "replace an existing run directory (default: refuse, exit 2)");
  run_cmd->add_flag("--realtime", run.realtime,
                    "pace by the wall clock (default: lockstep, deterministic)");
  run_cmd->add_option("--pace", run.pace,
                      "lockstep (deterministic, the same output), but sim time never runs ahead "
                      "of X times the wall clock (1: real time)");
  run_cmd->add_option("--exchange", run.exchange,
                      "how robots get their peers' states, over the scenario's network.exchange: "
                      "direct or relay (lockstep only, not with --realtime)");
  run_cmd->add_option("--domain", run.domain,
                      "DDS domain id (default: the first free one from 1 up; with discovery hub "
                      "or --netns at most about 100)");
  run_cmd->add_option("--lease", run.lease_s, "liveliness lease [s] (default 1)");
  run_cmd->add_option("--startup-timeout", run.startup_s,
                      "how long processes wait for each other [s] (default 30)");
  run_cmd->add_option("--timeout", run.timeout_s,
                      "the longest the run may take [s] (default: startup timeout + 120 + "
                      "duration_s x 4 in lockstep, x 1 with --realtime, x 1/X with --pace X; none "
                      "with --view in lockstep: the page may pause the run); "
                      "then it is stopped and the exit code is 124");
  run_cmd->add_option("--view", run.view_port,
                      "[PORT] live view: formation_spy serve on the run's domain (default port "
                      "8765), started before the run, stopped with it (docs/viewer.md)");
  bool no_plots = false;
  run_cmd->add_flag("--no-plots", no_plots, "skip the plots");
  run_cmd->add_option("--log-level", run.log_level,
                      "trace, debug, info, warn, error (default info)");
  run_cmd->add_option("--discovery", run.discovery,
                      "mesh (every process finds every other one), hub (robots announce "
                      "themselves only to the world and the planner; a relay run), auto "
                      "(default: hub for a relay run, else mesh); docs/dds.md");
  run_cmd->add_option("--netns", run.netns,
                      "spread the run over these network namespaces, one host each "
                      "(comma-separated; needs root)");
  run_cmd->add_option("--only", run.only,
                      "start only these processes here, e.g. world,planner,robot_1 (default: all)");
  run_cmd->add_option("--secure", run.secure,
                      "DDS Security: every process with its own identity from DIR "
                      "(launch_scripts/make_security.sh DIR --scenario SCENARIO)");
  run_cmd->add_option("--build-dir", run.build_dir, "where the programs are built")
      ->capture_default_str();
  run_cmd->add_option("--source-dir", run.source_dir, "the source tree")->capture_default_str();

  std::string plan_scenario;
  int plan_hosts = 1;
  int plan_domain = -1;
  CLI::App* plan_cmd =
      app.add_subcommand("plan",
                         "the participant plan of a scenario's run as JSON: each process's host, "
                         "participant index and discovery port (docs/launcher.md)");
  plan_cmd->add_option("scenario", plan_scenario, "scenario YAML file")
      ->required()
      ->check(CLI::ExistingFile);
  plan_cmd->add_option("--hosts", plan_hosts, "hosts (network namespaces) the robots spread over")
      ->check(CLI::PositiveNumber);
  plan_cmd->add_option("--domain", plan_domain, "DDS domain of the ports (default: none given)")
      ->check(CLI::Range(0, kLastDomain));

  int port_domain = 0, port_index = 0;
  CLI::App* port_cmd =
      app.add_subcommand("port",
                         "the unicast discovery port of a participant index on a domain "
                         "(7400 + 250 domain + 10 + 2 index; its data port is one higher)");
  port_cmd->add_option("--domain", port_domain, "DDS domain id")
      ->required()
      ->check(CLI::Range(0, kLastDomain));
  port_cmd->add_option("--index", port_index, "participant index (default 0)")
      ->check(CLI::Range(0, kMaxParticipantIndex));

  int lock_first = kFirstDomain, lock_last = kLastDomain;
  CLI::App* lock_cmd = app.add_subcommand(
      "lock-domain",
      "takes the first free DDS domain from --first to --last (the lock every run takes), "
      "prints it and holds the lock until its standard output's reader is gone: in a shell, "
      "exec {fd}< <(formation_launch lock-domain); read -r -u \"$fd\" domain");
  lock_cmd->add_option("--first", lock_first, "first domain tried")
      ->check(CLI::Range(0, kLastDomain));
  lock_cmd->add_option("--last", lock_last, "last domain tried")->check(CLI::Range(0, kLastDomain));

  std::vector<std::string> args = ViewDefault(argc, argv);
  std::vector<char*> arg_pointers;
  for (std::string& a : args) arg_pointers.push_back(a.data());
  if (const auto exit_code = formation::io::ParseCommandLine(
          app, static_cast<int>(arg_pointers.size()), arg_pointers.data())) {
    return *exit_code;
  }
#ifdef FORMATION_WITH_PYTHON
  formation::python::RegisterPythonLaws();  // a scenario with a python: law loads as in the nodes
#endif
  try {
    if (*run_cmd) {
      run.plots = !no_plots;
      return RunScenario(run);
    }
    if (*port_cmd) {
      std::cout << DiscoveryPort(port_domain, port_index) << "\n";
      return 0;
    }
    if (*lock_cmd) return HoldDomain(lock_first, lock_last);
    const formation::Scenario scenario = formation::io::LoadScenario(plan_scenario);
    std::vector<int> ids;
    for (const auto& r : scenario.robots) ids.push_back(r.id);
    const ParticipantPlan plan = MakeParticipantPlan(ids, plan_hosts);
    nlohmann::ordered_json j;
    j["per_host"] = plan.per_host;
    j["max_index"] = plan.max_index;
    j["fits"] = plan.Fits();
    if (plan_domain >= 0) {
      j["domain"] = plan_domain;
      j["top_port"] = plan.TopPort(plan_domain);
    }
    j["processes"] = nlohmann::ordered_json::array();
    for (const Placement& p : plan.processes) {
      nlohmann::ordered_json e{{"name", p.name}, {"host", p.host}, {"index", p.index}};
      if (plan_domain >= 0) e["discovery_port"] = DiscoveryPort(plan_domain, p.index);
      j["processes"].push_back(e);
    }
    std::cout << j.dump(2) << "\n";
    return 0;
  } catch (const UsageError& e) {
    std::cerr << "run_scenario: " << e.what() << "\n";
    return formation::io::kUsageExitCode;
  } catch (const formation::io::ScenarioError& e) {
    std::cerr << e.what() << "\n";
    return formation::io::kUsageExitCode;
  } catch (const std::exception& e) {
    std::cerr << "formation_launch: " << e.what() << "\n";
    return 1;
  }
}
