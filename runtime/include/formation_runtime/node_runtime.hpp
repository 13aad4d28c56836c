// What every node process shares: clean shutdown on SIGINT/SIGTERM through a
// guard condition, the common command-line options, logging, the timing
// constants of the protocol, the exit-code ladder, and the loop of a node
// whose samples are handled in DDS listeners while its own thread watches.
#pragma once

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include "formation_dds/duration.hpp"
#include "formation_dds/waitset.hpp"

namespace formation::runtime {

/// The protocol's timing constants, in one place (docs/dds.md#timing).
namespace timing {
/// A node's thread wakes at least this often to watch the run (signals and
/// the end of the run wake it at once).
inline constexpr std::chrono::milliseconds kWatchPeriod{100};
/// After this long with nothing received and nothing sent, the world
/// repeats its tick and a robot its last two outputs. Nothing is lost on a
/// reliable link, but an outsider's burst can push a sample out of a
/// reader's keep-last history before the reader identifies the outsider;
/// receivers ignore repeats of what they hold. Not "no step for 100 ms":
/// a step of a large team can take longer, and repeats would only add load.
inline constexpr std::chrono::milliseconds kRepeatAfter{100};
/// Start-up waits for matching and the barrier, between checks of the
/// signals and of the start-up deadline.
inline constexpr std::chrono::milliseconds kStartupSlice{100};
/// Start-up polls of the matching by participant (no event tells it).
inline constexpr std::chrono::milliseconds kStartupPoll{10};
/// A robot's wait for the mission and the obstacles, between takes.
inline constexpr std::chrono::milliseconds kSetupPoll{20};
/// A live process silent for this many leases fails the run: a dead one is
/// detected by its lease long before, so this catches only a live process
/// that stopped answering (a bug, or one paused much longer than a lease).
inline constexpr int kSilentLeases = 20;
}  // namespace timing

/// Thrown on the node's thread when SIGINT or SIGTERM asked it to stop.
struct Interrupted : std::runtime_error {
  Interrupted() : std::runtime_error("interrupted by a signal") {}
};

/// The exit-code ladder of every node: runs `body` and returns its code, or
/// 2 for a configuration error (`ConfigurationError`, e.g. a bad scenario),
/// 130 when interrupted by a signal, 1 for any other error; each logged.
template <class ConfigurationError>
int RunWithExitCodes(const std::function<int()>& body) {
  try {
    return body();
  } catch (const ConfigurationError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const Interrupted& e) {
    spdlog::warn("{}: stopping", e.what());
    return 130;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}

/// The run of a node whose samples are handled where they arrive, in DDS
/// data-available listeners (one thread wake-up per sample less than a
/// waitset: docs/dds.md#listeners), while the node's own thread only
/// watches (signals, silent peers, repeats). The run's state is guarded by
/// mutex(); a listener's exception ends the run and is rethrown by Run().
class ListenerLoop {
 public:
  explicit ListenerLoop(const dds::Participant& participant) : wake_(participant) {}
  ListenerLoop(const ListenerLoop&) = delete;
  ListenerLoop& operator=(const ListenerLoop&) = delete;

  /// For a DataListener: runs `pump` under the lock unless the run has
  /// ended; skips a synchronous re-entry (a write delivered to this
  /// process's own reader, docs/dds.md#listeners).
  void FromListener(const std::function<void()>& pump);

  /// The node's thread until the run ends: under the lock, `watch` (take
  /// what arrived, check for silence, throw on a signal), then waits on
  /// `waitset` for at most timing::kWatchPeriod. Rethrows what a listener
  /// threw; what `watch` throws ends the run and propagates.
  void Run(dds::WaitSet& waitset, const std::function<void()>& watch);

  /// Ends the run (from `pump` or `watch`, under the lock).
  void End() { done_ = true; }
  bool ended() const { return done_; }
  std::mutex& mutex() { return mutex_; }
  /// Set when a listener ends the run or fails: attach it to the waitset
  /// given to Run().
  dds::GuardCondition& wake() { return wake_; }

 private:
  dds::GuardCondition wake_;
  std::mutex mutex_;
  std::exception_ptr error_;  ///< what a listener's pump threw
  bool done_ = false;
};

/// Options every node takes, with the same meaning everywhere.
struct NodeOptions {
  int domain = 0;                   ///< DDS domain id (default: $FORMATION_DDS_DOMAIN or 0)
  double lease_s = 1.0;             ///< liveliness lease of the per-step topics [s]
  double startup_timeout_s = 30.0;  ///< how long to wait for the other processes at start-up [s]
  int max_participants = 0;         ///< loopback config: processes on this host (0: robots + 8)
  std::string log_level = "info";   ///< trace, debug, info, warn, error

  dds::Duration lease() const;
  dds::Duration startup_timeout() const;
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
  void Watch(dds::GuardCondition& guard);
  /// Forgets the guard condition (call before it is destroyed).
  void Unwatch();
  /// A SIGINT/SIGTERM has arrived: taken by the watcher thread, or still
  /// pending for the process (sent but the watcher has not run yet, e.g. a
  /// process continued after SIGSTOP with SIGTERM waiting: its other threads
  /// may run first and must see it too).
  bool Requested() const;
  int Signal() const { return signal_.load(); }

 private:
  std::atomic<bool> requested_{false};
  std::atomic<int> signal_{0};
  int signal_fd_ = -1;  ///< signalfd of SIGINT and SIGTERM
  int stop_fd_ = -1;    ///< eventfd: the destructor wakes the watcher
  std::mutex mutex_;    ///< guards guard_
  dds::GuardCondition* guard_ = nullptr;
  std::thread thread_;
};

/// Watches a guard condition for the lifetime of the scope.
class ScopedWatch {
 public:
  ScopedWatch(ShutdownSignals& signals, dds::GuardCondition& guard) : signals_(signals) {
    signals_.Watch(guard);
  }
  ~ScopedWatch() { signals_.Unwatch(); }
  ScopedWatch(const ScopedWatch&) = delete;
  ScopedWatch& operator=(const ScopedWatch&) = delete;

 private:
  ShutdownSignals& signals_;
};

}  // namespace formation::runtime
