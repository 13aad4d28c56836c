// What every node process shares: clean shutdown on SIGINT/SIGTERM through a
// guard condition, the common command-line options, and logging.
#pragma once

#include <CLI/CLI.hpp>

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "formation_transport/duration.hpp"
#include "formation_transport/waitset.hpp"

namespace formation::transport {

/// Options every node takes, with the same meaning everywhere.
struct NodeOptions {
  int domain = 0;                   ///< DDS domain id (default: $FORMATION_DDS_DOMAIN or 0)
  double lease_s = 1.0;             ///< liveliness lease of the per-step topics [s]
  double startup_timeout_s = 30.0;  ///< how long to wait for the other processes at start-up [s]
  int max_participants = 0;         ///< loopback config: processes on this host (0: robots + 8)
  std::string log_level = "info";   ///< trace, debug, info, warn, error

  Duration lease() const;
  Duration startup_timeout() const;
};

/// Adds the NodeOptions flags to a CLI11 app.
void AddNodeOptions(CLI::App& app, NodeOptions& options);

/// Sets up spdlog's default logger: "[time] [node] level: message" on stderr.
void SetUpLogging(const std::string& node_name, const std::string& level);

/// Configures the loopback DDS setup (unless CYCLONEDDS_URI is set) for a run
/// with n_robots robots; call before creating the participant.
void ConfigureTransport(const NodeOptions& options, int n_robots);

/// SIGINT/SIGTERM handling for a DDS process. The constructor blocks both
/// signals in the calling thread (create it first in main, before DDS starts
/// its threads, so they inherit the mask) and starts a thread that waits for
/// them; on a signal it sets Requested() and triggers the guard condition
/// given to Watch(), waking the node's waitset.
class ShutdownSignals {
 public:
  ShutdownSignals();
  ~ShutdownSignals();
  ShutdownSignals(const ShutdownSignals&) = delete;
  ShutdownSignals& operator=(const ShutdownSignals&) = delete;

  /// The guard condition to trigger (attached to the node's waitset).
  void Watch(GuardCondition& guard);
  /// Forgets the guard condition (call before it is destroyed).
  void Unwatch();
  bool Requested() const { return requested_.load(); }
  int Signal() const { return signal_.load(); }

 private:
  std::atomic<bool> requested_{false};
  std::atomic<int> signal_{0};
  int signal_fd_ = -1;  ///< signalfd of SIGINT and SIGTERM
  int stop_fd_ = -1;    ///< eventfd: the destructor wakes the watcher
  std::mutex mutex_;    ///< guards guard_
  GuardCondition* guard_ = nullptr;
  std::thread thread_;
};

/// Watches a guard condition for the lifetime of the scope.
class ScopedWatch {
 public:
  ScopedWatch(ShutdownSignals& signals, GuardCondition& guard) : signals_(signals) {
    signals_.Watch(guard);
  }
  ~ScopedWatch() { signals_.Unwatch(); }
  ScopedWatch(const ScopedWatch&) = delete;
  ScopedWatch& operator=(const ScopedWatch&) = delete;

 private:
  ShutdownSignals& signals_;
};

}  // namespace formation::transport
