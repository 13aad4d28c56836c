// A scenario as a multi-process system: one world_node, one planner_node
// and one robot_node per robot on a private DDS domain, supervised until the
// world ends (the program behind launch_scripts/run_scenario.sh).
#pragma once

#include <stdexcept>
#include <string>

namespace formation::launch {

/// A run that cannot start (bad option, bad scenario, a missing program or
/// identity, no free domain): the launcher says why and exits 2, nothing
/// started.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The command line of `formation_launch run` (the values as given; the
/// run checks them and says which is wrong).
struct RunOptions {
  std::string scenario;            ///< the scenario file
  std::string out;                 ///< run directory ("": runs/<scenario file stem> in source_dir)
  bool force = false;              ///< replace an existing run directory
  bool realtime = false;           ///< pace by the wall clock (default: lockstep)
  std::string pace;                ///< lockstep paced at X times the wall clock ("": unpaced)
  std::string exchange;            ///< "direct", "relay" or "" (the scenario's network.exchange)
  std::string domain;              ///< DDS domain id ("": the first free one from 1 up)
  std::string lease_s = "1";       ///< liveliness lease [s]
  std::string startup_s = "30";    ///< how long processes wait for each other [s]
  std::string timeout_s;           ///< the longest the run may take [s] ("": from duration_s)
  int view_port = -1;              ///< live-view port (-1: no live view)
  bool plots = true;               ///< make the plots
  std::string log_level = "info";  ///< the nodes' log level
  std::string discovery = "auto";  ///< mesh, hub or auto
  std::string netns;               ///< comma-separated network namespaces ("": none)
  std::string only;                ///< comma-separated processes to start here ("": all)
  std::string secure;              ///< DDS Security directory ("": none)
  std::string build_dir;           ///< where the programs are built
  std::string source_dir;          ///< the source tree (transport/config, launch_scripts)
};

/// Runs the scenario. Returns the exit code: the world's (0 for a complete
/// run; 1 if the run directory is not complete), 124 after --timeout, 130
/// after SIGINT or SIGTERM, or without a local world (--only) the
/// processes'. Throws UsageError before anything started.
int RunScenario(const RunOptions& options);

}  // namespace formation::launch
