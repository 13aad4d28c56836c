// What the launcher says about a process that died by a signal: which
// signal, and for one whose default action dumps a core, the core (moved
// beside the process's log as core.NAME.PID) and gdb's backtrace of it
// (appended to the log; the crashing thread also on stderr).
#pragma once

#include <sys/types.h>

#include <ostream>
#include <string>

namespace formation::launch {

/// Where the kernel writes cores, read once before the processes start.
struct CorePolicy {
  std::string core_pattern = "core";  ///< /proc/sys/kernel/core_pattern
  bool core_uses_pid = false;         ///< /proc/sys/kernel/core_uses_pid
  std::string cwd;         ///< the processes' working directory (a relative pattern's base)
  std::string since_path;  ///< a file made before the processes started: a core must be newer
  /// Reads the kernel's settings; `cwd` is the launcher's.
  static CorePolicy OfThisMachine(const std::string& since_path);
};

/// Raises the soft core size limit to the hard one (children inherit it).
void EnableCores();

/// The glob pattern of the core of process `pid` under `policy`'s
/// core_pattern (a plain, non-pipe pattern): %p and %P are the pid, %% a
/// percent sign, any other specifier anything; ".PID" appended when
/// core_uses_pid is set and the pattern names no pid; relative to cwd.
std::string CoreGlob(const CorePolicy& policy, pid_t pid);

/// The report of one process that ended by itself.
struct Death {
  std::string name;          ///< its name ("robot_2")
  pid_t pid = 0;             ///< its pid
  std::string exe;           ///< its program (for gdb)
  int exit_code = 0;         ///< as a shell reports it (128 + signal)
  int signal = 0;            ///< the signal that killed it, or 0
  bool core_dumped = false;  ///< whether the kernel says it dumped a core (WCOREDUMP)
};

/// Says on `err` how process `death` died if a signal killed it, finds its
/// core in `logs_dir` (core.NAME.PID) and appends gdb's backtrace to
/// `logs_dir`/NAME.log. Returns the note for the summary: " (killed by
/// SIGSEGV)", or "" for a process that exited.
std::string ReportDeath(const Death& death, const CorePolicy& policy, const std::string& logs_dir,
                        std::ostream& err);

}  // namespace formation::launch
