#include "formation_launch/crash_report.hpp"

#include <glob.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "formation_launch/process.hpp"

namespace formation::launch {

namespace fs = std::filesystem;

namespace {

std::string ReadFirstLine(const std::string& path, const std::string& fallback) {
  std::ifstream in(path);
  std::string line;
  return std::getline(in, line) ? line : fallback;
}

std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// Runs `command` (a shell command line); its stdout and stderr, and
/// whether it exited 0.
bool Capture(const std::string& command, std::string& output) {
  output.clear();
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return false;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) output.append(buffer, n);
  return ::pclose(pipe) == 0;
}

bool HaveCommand(const std::string& name) {
  std::string ignored;
  return Capture("command -v " + Quote(name), ignored);
}

std::string CoreLimit() {
  rlimit limit{};
  if (::getrlimit(RLIMIT_CORE, &limit) != 0) return "?";
  if (limit.rlim_cur == RLIM_INFINITY) return "unlimited";
  return std::to_string(limit.rlim_cur / 512);  // as the shell's ulimit -c: 512-byte blocks
}

bool NewerThan(const std::string& a, const std::string& b) {
  struct stat sa {
  }, sb{};
  if (::stat(a.c_str(), &sa) != 0) return false;
  if (b.empty() || ::stat(b.c_str(), &sb) != 0) return true;
  return sa.st_mtim.tv_sec != sb.st_mtim.tv_sec ? sa.st_mtim.tv_sec > sb.st_mtim.tv_sec
                                                : sa.st_mtim.tv_nsec > sb.st_mtim.tv_nsec;
}

/// The core of `death`, moved (or, from systemd-coredump, written) to
/// logs_dir/core.NAME.PID: its path, or "" with the reason in `why`.
std::string FindCore(const Death& death, const CorePolicy& policy, const std::string& logs_dir,
                     std::string& why) {
  const std::string dest = logs_dir + "/core." + death.name + "." + std::to_string(death.pid);
  const std::string& pattern = policy.core_pattern;
  if (!pattern.empty() && pattern[0] == '|') {
    if (pattern.find("systemd-coredump") != std::string::npos) {
      if (!HaveCommand("coredumpctl")) {
        why = "core_pattern pipes to systemd-coredump but there is no coredumpctl";
        return "";
      }
      std::string ignored;
      for (int i = 0; i < 50; ++i) {  // systemd-coredump stores it a moment after the death
        if (Capture("coredumpctl --no-pager -q dump " + std::to_string(death.pid) + " -o " +
                        Quote(dest),
                    ignored)) {
          return dest;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
      why = "coredumpctl has no core of pid " + std::to_string(death.pid);
      return "";
    }
    why = "core_pattern pipes cores to " + pattern.substr(0, pattern.find(' ')) +
          " (as root: sysctl -w kernel.core_pattern=core)";
    return "";
  }
  const std::string glob_pattern = CoreGlob(policy, death.pid);
  glob_t found{};
  std::string newest;
  if (::glob(glob_pattern.c_str(), 0, nullptr, &found) == 0) {
    for (std::size_t i = 0; i < found.gl_pathc; ++i) {
      const std::string candidate = found.gl_pathv[i];
      if (!fs::is_regular_file(candidate) || !NewerThan(candidate, policy.since_path)) continue;
      if (newest.empty() || NewerThan(candidate, newest)) newest = candidate;
    }
  }
  ::globfree(&found);
  if (newest.empty()) {
    why = "no core at " + glob_pattern + " (core_pattern '" + pattern + "', ulimit -c " +
          CoreLimit() + ")";
    return "";
  }
  std::error_code ec;
  fs::rename(newest, dest, ec);
  return ec ? newest : dest;
}

}  // namespace

CorePolicy CorePolicy::OfThisMachine(const std::string& since_path) {
  CorePolicy p;
  p.core_pattern = ReadFirstLine("/proc/sys/kernel/core_pattern", "core");
  p.core_uses_pid = ReadFirstLine("/proc/sys/kernel/core_uses_pid", "0") == "1";
  p.cwd = fs::current_path().string();
  p.since_path = since_path;
  return p;
}

void EnableCores() {
  rlimit limit{};
  if (::getrlimit(RLIMIT_CORE, &limit) != 0) return;
  limit.rlim_cur = limit.rlim_max;
  ::setrlimit(RLIMIT_CORE, &limit);
}

std::string CoreGlob(const CorePolicy& policy, pid_t pid) {
  const std::string& in = policy.core_pattern;
  std::string out;
  bool names_pid = false;
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (in[i] != '%' || i + 1 == in.size()) {
      out += in[i];
      continue;
    }
    const char spec = in[++i];
    if (spec == '%') {
      out += '%';
    } else if (spec == 'p' || spec == 'P') {
      out += std::to_string(pid);
      names_pid = true;
    } else {
      out += '*';  // %e (the crashing thread's name), %t (the time), ...
    }
  }
  if (policy.core_uses_pid && !names_pid) out += "." + std::to_string(pid);
  if (out.empty() || out[0] != '/') out = policy.cwd + "/" + out;
  return out;
}

std::string ReportDeath(const Death& death, const CorePolicy& policy, const std::string& logs_dir,
                        std::ostream& err) {
  if (death.signal == 0) return "";
  const std::string sig = SignalName(death.signal);
  const std::string where =
      "(pid " + std::to_string(death.pid) + ", exit " + std::to_string(death.exit_code);
  const std::string head = "run_scenario: " + death.name + ": killed by " + sig + " " + where;
  if (!DumpsCore(death.signal)) {
    err << head << ")\n";
    return " (killed by " + sig + ")";
  }
  if (!death.core_dumped) {
    err << head << ", no core dumped: ulimit -c " << CoreLimit() << ")\n";
    return " (killed by " + sig + ")";
  }
  std::string why;
  const std::string core = FindCore(death, policy, logs_dir, why);
  const std::string core_name = fs::path(core).filename().string();
  if (core.empty()) {
    err << head << ", core dumped; " << why << ")\n";
  } else if (!HaveCommand("gdb")) {
    err << head << "); core: " << core << " (no gdb for a backtrace)\n";
  } else {
    std::string bt;
    Capture(
        "timeout 60 gdb -nx -q -batch -ex 'set pagination off' -ex 'echo --- the crashing "
        "thread:\\n' -ex bt -ex 'echo --- every thread:\\n' -ex 'thread apply all bt' " +
            Quote(death.exe) + " " + Quote(core),
        bt);
    while (!bt.empty() && bt.back() == '\n') bt.pop_back();
    {
      // Named by file name: the logs move into the run directory at the end.
      std::ofstream log(logs_dir + "/" + death.name + ".log", std::ios::app);
      log << "---- run_scenario: killed by " << sig << "; gdb backtrace of " << core_name << " ("
          << fs::path(death.exe).filename().string() << "):\n"
          << bt << "\n---- end of the backtrace\n";
    }
    err << head << "); core: " << core_name
        << " beside its log; backtrace in its log; the crashing thread:\n";
    std::istringstream lines(bt);
    std::string line;
    bool on = false;
    int shown = 0;
    while (std::getline(lines, line) && shown < 25) {
      if (line.rfind("--- the crashing thread:", 0) == 0) {
        on = true;
      } else if (line.rfind("--- every thread:", 0) == 0) {
        break;
      } else if (on && !line.empty() && line[0] == '#') {
        err << line << "\n";
        ++shown;
      }
    }
  }
  return " (killed by " + sig + ")";
}

}  // namespace formation::launch
