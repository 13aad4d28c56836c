#include "formation_launch/process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <map>
#include <stdexcept>
#include <system_error>

extern char** environ;

namespace formation::launch {

namespace {

/// The launcher's environment with `extra` (VAR=value) put over it.
std::vector<std::string> Environment(const std::vector<std::string>& extra) {
  std::map<std::string, std::string> vars;
  std::vector<std::string> order;
  auto put = [&](const std::string& entry) {
    const std::string key = entry.substr(0, entry.find('='));
    if (!vars.contains(key)) order.push_back(key);
    vars[key] = entry;
  };
  for (char** e = environ; *e != nullptr; ++e) put(*e);
  for (const std::string& e : extra) put(e);
  std::vector<std::string> out;
  out.reserve(order.size());
  for (const std::string& key : order) out.push_back(vars[key]);
  return out;
}

std::vector<char*> Pointers(std::vector<std::string>& strings) {
  std::vector<char*> p;
  for (std::string& s : strings) p.push_back(s.data());
  p.push_back(nullptr);
  return p;
}

}  // namespace

Process::Process(const ProcessSpec& spec) : name_(spec.name), exe_(spec.exe) {
  if (spec.argv.empty()) throw std::invalid_argument("Process " + spec.name + ": no command");
  if (exe_.empty()) exe_ = spec.argv[0];
  std::vector<std::string> args = spec.argv;
  std::vector<std::string> env = Environment(spec.env);
  std::vector<char*> argv = Pointers(args);
  std::vector<char*> envp = Pointers(env);
  const int log = ::open(spec.log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log < 0) {
    throw std::system_error(errno, std::generic_category(), "cannot open " + spec.log_path);
  }
  const int null = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int e = errno;
    ::close(log);
    if (null >= 0) ::close(null);
    throw std::system_error(e, std::generic_category(), "cannot start " + spec.name);
  }
  if (pid == 0) {  // the child: async-signal-safe calls only
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    if (null >= 0) ::dup2(null, STDIN_FILENO);
    ::dup2(log, STDOUT_FILENO);
    ::dup2(log, STDERR_FILENO);
    ::execvpe(argv[0], argv.data(), envp.data());
    const char* why = "formation_launch: cannot execute the program\n";
    [[maybe_unused]] const ssize_t w = ::write(STDERR_FILENO, why, strlen(why));
    ::_exit(127);
  }
  ::close(log);
  if (null >= 0) ::close(null);
  pid_ = pid;
}

bool Process::Running() {
  if (wait_status_) return false;
  int status = 0;
  const pid_t r = ::waitpid(pid_, &status, WNOHANG);
  if (r == pid_) {
    wait_status_ = status;
    return false;
  }
  if (r < 0 && errno == ECHILD) {  // reaped elsewhere: its status is lost
    wait_status_ = 0;
    return false;
  }
  return true;
}

char Process::State() {
  if (!Running()) return '\0';
  std::ifstream stat("/proc/" + std::to_string(pid_) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return '\0';
  // pid (comm) S ...: the comm may hold spaces and parentheses.
  const std::size_t close = line.rfind(") ");
  if (close == std::string::npos || close + 2 >= line.size()) return '\0';
  return line[close + 2];
}

void Process::Signal(int signal) {
  if (!wait_status_) ::kill(pid_, signal);
}

void Process::Wait() {
  while (!wait_status_) {
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, 0);
    if (r == pid_) {
      wait_status_ = status;
    } else if (r < 0 && errno != EINTR) {
      wait_status_ = 0;
    }
  }
}

int Process::ExitCode() const {
  if (!wait_status_) throw std::logic_error(name_ + ": ExitCode before it ended");
  if (WIFSIGNALED(*wait_status_)) return 128 + WTERMSIG(*wait_status_);
  return WEXITSTATUS(*wait_status_);
}

int Process::TermSignal() const {
  if (!wait_status_) throw std::logic_error(name_ + ": TermSignal before it ended");
  return WIFSIGNALED(*wait_status_) ? WTERMSIG(*wait_status_) : 0;
}

bool Process::CoreDumped() const {
  if (!wait_status_) throw std::logic_error(name_ + ": CoreDumped before it ended");
  return WIFSIGNALED(*wait_status_) && WCOREDUMP(*wait_status_);
}

std::string SignalName(int signal) {
  const char* abbrev = sigabbrev_np(signal);
  return abbrev != nullptr ? std::string("SIG") + abbrev : std::to_string(signal);
}

bool DumpsCore(int signal) {
  switch (signal) {
    case SIGQUIT:
    case SIGILL:
    case SIGTRAP:
    case SIGABRT:
    case SIGBUS:
    case SIGFPE:
    case SIGSEGV:
    case SIGSYS:
    case SIGXCPU:
    case SIGXFSZ:
      return true;
    default:
      return false;
  }
}

}  // namespace formation::launch

namespace formation::launch {

int RunForOutput(const std::vector<std::string>& argv, std::string& output) {
  output.clear();
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw std::system_error(errno, std::generic_category(), "pipe");
  std::vector<std::string> args = argv;
  std::vector<char*> p = Pointers(args);
  const int null = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  const pid_t pid = ::fork();
  if (pid < 0) throw std::system_error(errno, std::generic_category(), "fork");
  if (pid == 0) {
    if (null >= 0) ::dup2(null, STDIN_FILENO);
    ::dup2(fds[1], STDOUT_FILENO);
    ::execvp(p[0], p.data());
    ::_exit(127);
  }
  ::close(fds[1]);
  if (null >= 0) ::close(null);
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n > 0) {
      output.append(buffer, static_cast<std::size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : WEXITSTATUS(status);
}

}  // namespace formation::launch
