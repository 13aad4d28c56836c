// Watching and stopping the processes of a run. Every wait is bounded: a
// deadline for the run, a grace period for the others once the lead (the
// world) has ended, SIGTERM with SIGCONT (a process stopped by SIGSTOP acts
// on nothing else), then SIGKILL. Who had to be stopped, and how, goes into
// the summary.
#pragma once

#include <csignal>
#include <deque>
#include <ostream>
#include <string>
#include <vector>

#include "formation_launch/crash_report.hpp"
#include "formation_launch/process.hpp"

namespace formation::launch {

/// Exit codes of a supervised run (besides the lead's own).
inline constexpr int kTimeoutExitCode = 124;    ///< the run did not end within its time-out
inline constexpr int kInterruptExitCode = 130;  ///< SIGINT or SIGTERM to the launcher

/// What a process is to the run.
enum class Role {
  kLead,       ///< decides the run (the world): its exit code is the run's
  kMember,     ///< ends once the lead has ended (planner, robots)
  kBystander,  ///< runs until the run is over, then is stopped (the live-view bridge)
};

/// The processes of a run, in start order. Whatever is still running when
/// the Team is destroyed gets SIGTERM + SIGCONT, up to 1 s, then SIGKILL.
class Team {
 public:
  Team() = default;
  Team(const Team&) = delete;
  Team& operator=(const Team&) = delete;
  ~Team();
  /// Starts `spec` (throws as Process does). The reference stays valid
  /// while the Team lives.
  Process& Start(const ProcessSpec& spec, Role role);
  std::deque<Process>& processes() { return processes_; }
  std::vector<Role>& roles() { return roles_; }
  /// SIGTERM + SIGCONT to every running process, up to `wait_s` for them
  /// to end, then SIGKILL; reaps them all.
  void StopAll(double wait_s);

 private:
  std::deque<Process> processes_;
  std::vector<Role> roles_;
};

/// The bounds of the supervision.
struct SupervisionParams {
  double timeout_s = 150.0;  ///< the longest the run may take [s]
  double grace_s = 4.0;      ///< after the lead ended: how long the others may take to end [s];
                             ///< also how long a lead stopped by SIGSTOP may be alone
  double term_wait_s = 2.0;  ///< after SIGTERM, before SIGKILL [s]
  double poll_s = 0.1;       ///< poll period [s]
};

/// Why the watching ended.
enum class EndCause {
  kEnded,        ///< the lead (or, without one, every member) ended by itself
  kTimeout,      ///< timeout_s passed first
  kLeadStopped,  ///< the lead is stopped (SIGSTOP) and every other process has ended
  kInterrupted,  ///< the launcher got SIGINT or SIGTERM
};

/// The outcome: how the run ended, its exit code and the summary items
/// ("world: exit 0", "robot_2: exit 139 (killed by SIGSEGV)", "robot_3:
/// stopped (143)", "view: stopped (0)").
struct SupervisionResult {
  EndCause cause = EndCause::kEnded;
  int exit_code = 0;  ///< the lead's; without one the first non-zero member's; 124 after a time-out
  std::vector<std::string> summary;
};

/// Watches `team` until it ends as described above, then stops whatever
/// is left. Explains who was stopped, and any death by signal (ReportDeath,
/// with cores found under `policy` and put in `logs_dir`), on `err`. On an
/// interrupt it stops everything at once (up to 1 s) and returns with
/// kInterruptExitCode.
SupervisionResult Supervise(Team& team, const SupervisionParams& params, const CorePolicy& policy,
                            const std::string& logs_dir, std::ostream& err);

/// SIGINT and SIGTERM to the launcher set a flag (Interrupted) instead of
/// ending it, so that it can stop its processes first.
void InstallInterruptHandlers();
/// Whether SIGINT or SIGTERM has arrived since InstallInterruptHandlers (or
/// ClearInterrupt).
bool Interrupted();
void ClearInterrupt();

}  // namespace formation::launch
