// One child process of the launcher: started with its output in a log file,
// polled without blocking, signalled, reaped. No shell in between: the pid
// is the program's.
#pragma once

#include <sys/types.h>

#include <optional>
#include <string>
#include <vector>

namespace formation::launch {

/// What to start.
struct ProcessSpec {
  std::string name;               ///< the process's name in messages ("robot_2")
  std::vector<std::string> argv;  ///< the command; argv[0] is looked up in PATH if it has no '/'
  std::vector<std::string> env;   ///< VAR=value put over the launcher's environment
  std::string log_path;  ///< its stdout and stderr (created or truncated); stdin is /dev/null
  std::string exe;       ///< the program whose core a crash leaves (default argv[0])
};

/// A started process. Not copyable; the launcher keeps them in a Team.
class Process {
 public:
  /// Starts `spec`. Throws std::system_error if the log cannot be opened or
  /// fork fails; a program that cannot be executed ends with exit 127.
  explicit Process(const ProcessSpec& spec);
  Process(Process&&) = default;
  Process& operator=(Process&&) = default;

  const std::string& name() const { return name_; }
  const std::string& exe() const { return exe_; }
  pid_t pid() const { return pid_; }

  /// Whether it has not ended yet (reaps it, without blocking, once it has).
  bool Running();
  /// Its state letter from /proc/PID/stat ('R', 'S', 'T' for stopped ...),
  /// or '\0' once it has ended.
  char State();
  /// Sends `signal` if it has not been reaped (a reaped pid may be reused).
  void Signal(int signal);
  /// Waits until it has ended (bounded only if it has ended or had SIGKILL).
  void Wait();

  /// Once ended: its exit code as a shell gives it (128 + the signal for a
  /// death by signal).
  int ExitCode() const;
  /// Once ended: the signal that killed it, or 0.
  int TermSignal() const;
  /// Once ended: whether it dumped a core.
  bool CoreDumped() const;
  bool Ended() const { return wait_status_.has_value(); }

 private:
  std::string name_;
  std::string exe_;
  pid_t pid_ = -1;
  std::optional<int> wait_status_;
};

/// "SIGSEGV" for SIGSEGV (the number as text for an unknown one).
std::string SignalName(int signal);
/// Whether the default action of `signal` dumps a core (signal(7)).
bool DumpsCore(int signal);

}  // namespace formation::launch

namespace formation::launch {

/// Runs `argv` to its end with stdin /dev/null and stderr the launcher's;
/// its stdout goes to `output`. Returns its exit code (128 + signal, 127 if
/// it cannot be executed).
int RunForOutput(const std::vector<std::string>& argv, std::string& output);

}  // namespace formation::launch
