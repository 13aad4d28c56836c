#include "formation_launch/supervisor.hpp"

#include <signal.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

namespace formation::launch {

namespace {

using Clock = std::chrono::steady_clock;

volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void OnInterrupt(int) {
  g_interrupted = 1;
}

Clock::duration Seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

void Sleep(double s) {
  std::this_thread::sleep_for(Seconds(s));
}

/// 150 for 150.0, 0.5 for 0.5.
std::string Number(double x) {
  std::ostringstream out;
  out << x;
  return out.str();
}

std::string OneDecimal(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f", x);
  return text;
}

}  // namespace

void InstallInterruptHandlers() {
  struct sigaction action {};
  action.sa_handler = OnInterrupt;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a sleep or a wait returns early
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

bool Interrupted() {
  return g_interrupted != 0;
}
void ClearInterrupt() {
  g_interrupted = 0;
}

Team::~Team() {
  StopAll(1.0);
}

Process& Team::Start(const ProcessSpec& spec, Role role) {
  processes_.emplace_back(spec);
  roles_.push_back(role);
  return processes_.back();
}

void Team::StopAll(double wait_s) {
  bool any = false;
  for (Process& p : processes_) {
    if (!p.Running()) continue;
    any = true;
    p.Signal(SIGTERM);
    p.Signal(SIGCONT);
  }
  if (!any) return;
  const auto end = Clock::now() + Seconds(wait_s);
  while (Clock::now() < end) {
    bool running = false;
    for (Process& p : processes_) running = p.Running() || running;
    if (!running) break;
    Sleep(0.05);
  }
  for (Process& p : processes_) {
    if (p.Running()) p.Signal(SIGKILL);
  }
  for (Process& p : processes_) p.Wait();
}

SupervisionResult Supervise(Team& team, const SupervisionParams& params, const CorePolicy& policy,
                            const std::string& logs_dir, std::ostream& err) {
  std::deque<Process>& ps = team.processes();
  const std::vector<Role>& roles = team.roles();
  const std::size_t n = ps.size();
  SupervisionResult result;
  auto interrupted = [&] {
    err << "run_scenario: interrupted\n";
    team.StopAll(1.0);
    result.cause = EndCause::kInterrupted;
    result.exit_code = kInterruptExitCode;
    return result;
  };
  auto death_note = [&](Process& p) {
    return ReportDeath({p.name(), p.pid(), p.exe(), p.ExitCode(), p.TermSignal(), p.CoreDumped()},
                       policy, logs_dir, err);
  };
  auto any_running = [&](auto&& selected) {
    bool running = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (selected(i) && ps[i].Running()) running = true;
    }
    return running;
  };
  std::optional<std::size_t> lead;
  for (std::size_t i = 0; i < n; ++i) {
    if (roles[i] == Role::kLead) lead = i;
  }
  std::vector<bool> handled(n, false);
  const auto deadline = Clock::now() + Seconds(params.timeout_s);

  // The lead decides the run: wait for it (or, without one, for every
  // member), for at most timeout_s.
  if (lead) {
    Process& world = ps[*lead];
    bool stopped = false;  // stopped (SIGSTOP) and alone since stopped_since
    Clock::time_point stopped_since = Clock::now();
    while (world.Running()) {
      if (Interrupted()) return interrupted();
      const auto now = Clock::now();
      if (now > deadline) {
        result.cause = EndCause::kTimeout;
        break;
      }
      // A lead stopped by SIGSTOP after every member has gone cannot finish.
      const bool alone = !any_running([&](std::size_t i) { return roles[i] == Role::kMember; });
      if (world.State() == 'T' && alone) {
        if (!stopped) stopped_since = now;
        stopped = true;
        if (now - stopped_since > Seconds(params.grace_s)) {
          result.cause = EndCause::kLeadStopped;
          break;
        }
      } else {
        stopped = false;
      }
      Sleep(params.poll_s);
    }
    if (result.cause == EndCause::kEnded) {
      result.exit_code = world.ExitCode();
      const std::string note = death_note(world);
      result.summary.push_back(world.name() + ": exit " + std::to_string(world.ExitCode()) + note);
      handled[*lead] = true;
    } else {
      result.exit_code = kTimeoutExitCode;
      if (result.cause == EndCause::kTimeout) {
        err << "run_scenario: the world has not finished within --timeout "
            << Number(params.timeout_s) << " s: stopping the run\n";
      } else {
        err << "run_scenario: the world is stopped (SIGSTOP) and every other process has ended: "
               "stopping the run\n";
      }
    }
  } else {
    result.summary.push_back("world: not started here");
    while (any_running([&](std::size_t i) { return roles[i] == Role::kMember; })) {
      if (Interrupted()) return interrupted();
      if (Clock::now() > deadline) {
        result.cause = EndCause::kTimeout;
        result.exit_code = kTimeoutExitCode;
        err << "run_scenario: the processes have not finished within --timeout "
            << Number(params.timeout_s) << " s: stopping them\n";
        break;
      }
      Sleep(params.poll_s);
    }
  }

  // The others: a grace period (none after a time-out), then SIGTERM with
  // SIGCONT, then SIGKILL.
  auto in_order = [&](std::size_t i) { return roles[i] != Role::kBystander && !handled[i]; };
  const auto grace_end =
      Clock::now() + (result.cause == EndCause::kEnded ? Seconds(params.grace_s) : Seconds(0));
  while (Clock::now() < grace_end && any_running(in_order)) {
    if (Interrupted()) return interrupted();
    Sleep(0.05);
  }
  std::map<std::size_t, std::string> how;
  for (std::size_t i = 0; i < n; ++i) {
    if (!in_order(i) || !ps[i].Running()) continue;
    std::string& h = how[i];
    if (ps[i].State() == 'T') h = "stopped (SIGSTOP), ";
    h += result.cause == EndCause::kEnded
             ? "still running " + OneDecimal(params.grace_s) + " s after the world ended"
             : std::string("still running when the run was stopped");
    ps[i].Signal(SIGTERM);
    ps[i].Signal(SIGCONT);
    h += ": SIGTERM";
  }
  const auto term_end = Clock::now() + Seconds(params.term_wait_s);
  while (Clock::now() < term_end && any_running([&](std::size_t i) { return how.contains(i); })) {
    if (Interrupted()) return interrupted();
    Sleep(0.05);
  }
  for (auto& [i, h] : how) {
    if (ps[i].Running()) {
      ps[i].Signal(SIGKILL);
      h += ", SIGKILL " + Number(params.term_wait_s) + " s later";
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!in_order(i)) continue;
    Process& p = ps[i];
    p.Wait();  // bounded: it has ended, or had SIGKILL
    const int rc = p.ExitCode();
    if (how.contains(i)) {
      result.summary.push_back(p.name() + ": stopped (" + std::to_string(rc) + ")");
      err << "run_scenario: " << p.name() << " (pid " << p.pid() << ") " << how[i] << "; exit "
          << rc << "\n";
    } else {
      const std::string note = death_note(p);
      result.summary.push_back(p.name() + ": exit " + std::to_string(rc) + note);
    }
    // Without a lead, the run's exit code is that of the members.
    if (!lead && result.cause == EndCause::kEnded && rc != 0) result.exit_code = rc;
    handled[i] = true;
  }
  // The bystanders go with the run: SIGTERM, up to term_wait_s, then SIGKILL.
  for (std::size_t i = 0; i < n; ++i) {
    if (roles[i] != Role::kBystander) continue;
    Process& p = ps[i];
    p.Signal(SIGTERM);
    const auto end = Clock::now() + Seconds(params.term_wait_s);
    while (p.Running() && Clock::now() < end) Sleep(0.05);
    if (p.Running()) p.Signal(SIGKILL);
    p.Wait();
    result.summary.push_back(p.name() + ": stopped (" + std::to_string(p.ExitCode()) + ")");
  }
  return result;
}

}  // namespace formation::launch
