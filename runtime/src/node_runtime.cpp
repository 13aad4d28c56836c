#include "formation_runtime/node_runtime.hpp"

#include <poll.h>
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <system_error>

#include "formation_dds/config.hpp"
#include "formation_dds/listener.hpp"

namespace formation::runtime {

dds::Duration NodeOptions::lease() const {
  return std::chrono::duration_cast<dds::Duration>(std::chrono::duration<double>(lease_s));
}

dds::Duration NodeOptions::startup_timeout() const {
  return std::chrono::duration_cast<dds::Duration>(
      std::chrono::duration<double>(startup_timeout_s));
}

void AddNodeOptions(CLI::App& app, NodeOptions& options) {
  if (const char* env = std::getenv("FORMATION_DDS_DOMAIN")) options.domain = std::atoi(env);
  app.add_option("--domain", options.domain, "DDS domain id (default: $FORMATION_DDS_DOMAIN or 0)")
      ->check(CLI::Range(0, 230));
  app.add_option("--lease", options.lease_s,
                 "liveliness lease of the per-step topics [s]; a dead process is detected "
                 "within about one lease; every process of a run must use the same value")
      ->check(CLI::Range(0.05, 3600.0));
  app.add_option("--startup-timeout", options.startup_timeout_s,
                 "how long to wait for the other processes at start-up [s]")
      ->check(CLI::Range(0.1, 3600.0));
  app.add_option(
         "--max-participants", options.max_participants,
         "processes that may share the domain on this host (loopback config; 0: robots + 8)")
      ->check(CLI::Range(0, 120));
  app.add_option("--log-level", options.log_level, "trace, debug, info, warn or error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
}

void SetUpLogging(const std::string& node_name, const std::string& level) {
  auto logger = spdlog::stderr_color_mt(node_name);
  logger->set_pattern("[%H:%M:%S.%e] [%n] %l: %v");
  logger->set_level(spdlog::level::from_str(level));
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

void ConfigureTransport(const NodeOptions& options, int n_robots) {
  const int n = options.max_participants > 0
                    ? options.max_participants
                    : std::min(n_robots + 8, dds::kMaxLoopbackParticipants);
  if (dds::ConfigureLoopbackIfUnset(n)) {
    spdlog::debug("CYCLONEDDS_URI unset: loopback-only configuration for {} processes", n);
  } else {
    spdlog::debug("using CYCLONEDDS_URI from the environment");
  }
}

bool ShutdownSignals::Requested() const {
  if (requested_.load()) return true;
  sigset_t pending;
  if (sigpending(&pending) != 0) return false;
  return sigismember(&pending, SIGINT) == 1 || sigismember(&pending, SIGTERM) == 1;
}

ShutdownSignals::ShutdownSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  // The watcher sleeps in poll() on a signalfd (SIGINT, SIGTERM) and an
  // eventfd the destructor writes to: no periodic wake-up while running and
  // no wait at exit (a timed sigwait had each process linger up to one
  // period before it could exit).
  signal_fd_ = signalfd(-1, &set, SFD_CLOEXEC);
  if (signal_fd_ < 0) throw std::system_error(errno, std::generic_category(), "signalfd");
  stop_fd_ = eventfd(0, EFD_CLOEXEC);
  if (stop_fd_ < 0) {
    const int err = errno;
    close(signal_fd_);
    throw std::system_error(err, std::generic_category(), "eventfd");
  }
  thread_ = std::thread([this] {
    pollfd fds[2] = {{signal_fd_, POLLIN, 0}, {stop_fd_, POLLIN, 0}};
    while (true) {
      if (poll(fds, 2, -1) < 0) {
        if (errno == EINTR) continue;
        return;  // cannot wait any more: signals stay blocked, Requested() stays false
      }
      if (fds[1].revents != 0) return;
      if ((fds[0].revents & POLLIN) == 0) continue;
      signalfd_siginfo info{};
      if (read(signal_fd_, &info, sizeof info) != static_cast<ssize_t>(sizeof info)) continue;
      signal_.store(static_cast<int>(info.ssi_signo));
      requested_.store(true);
      std::lock_guard<std::mutex> lock(mutex_);
      if (guard_) {
        try {
          guard_->Set(true);
        } catch (...) {
          // The participant may already be gone; the flag is enough then.
        }
      }
    }
  });
}

ShutdownSignals::~ShutdownSignals() {
  const uint64_t one = 1;
  if (write(stop_fd_, &one, sizeof one) != static_cast<ssize_t>(sizeof one)) {
    // Cannot happen for an eventfd below its maximum; the join would hang.
    std::abort();
  }
  if (thread_.joinable()) thread_.join();
  close(stop_fd_);
  close(signal_fd_);
}

void ShutdownSignals::Watch(dds::GuardCondition& guard) {
  std::lock_guard<std::mutex> lock(mutex_);
  guard_ = &guard;
  if (requested_.load()) guard.Set(true);
}

void ShutdownSignals::Unwatch() {
  std::lock_guard<std::mutex> lock(mutex_);
  guard_ = nullptr;
}

void ListenerLoop::FromListener(const std::function<void()>& pump) {
  const dds::ReentryGuard reentry;
  if (!reentry.entered()) return;
  const std::lock_guard<std::mutex> lock(mutex_);
  if (done_ || error_) return;
  try {
    pump();
  } catch (...) {
    error_ = std::current_exception();  // rethrown by Run on the node's thread
  }
  if (done_ || error_) wake_.Set(true);
}

void ListenerLoop::Run(dds::WaitSet& waitset, const std::function<void()>& watch) {
  dds_attach_t triggered[8];
  while (true) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (error_) std::rethrow_exception(error_);
      if (done_) return;
      try {
        watch();
        if (done_) return;
      } catch (...) {
        // The run ends here: the listeners do nothing more (they may still
        // be called until the DataListeners are gone, while this unwinds).
        done_ = true;
        throw;
      }
    }
    waitset.Wait(triggered, timing::kWatchPeriod);
    wake_.Take();
  }
}

}  // namespace formation::runtime
