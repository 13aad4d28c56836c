// DataListener: a data-available listener on a reader (dds_create_listener,
// dds_lset_data_available, dds_set_listener), for the per-step topics of a
// lockstep run.
#pragma once

#include <dds/dds.h>

#include <atomic>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <vector>

namespace formation::dds {

// Calls `on_data` each time samples (or state changes) arrive on `reader`:
// on Cyclone's receive thread for samples from another process, inside
// dds_write on the writer's thread for samples from this process. Handling a sample there saves the
// wake-up of a waiting thread per sample (docs/dds.md#listeners: ~16 us one way with listeners
// against ~34 us with waitsets), which a lockstep step pays several times.
//
// Rules for `on_data` (what Cyclone allows in a listener):
//   - it may take from any reader and write to any writer;
//   - a write to a topic this process also reads is delivered to that
//     reader synchronously, in the writing thread: `on_data` of that reader
//     runs inside the write. Guard shared state with a mutex and skip
//     re-entrant calls (see ReentryGuard) instead of locking twice;
//   - it must not block for long: it holds up the receive thread.
// An exception escaping `on_data` is caught and kept: TakeError() hands it
// to the node's thread, which rethrows it (listeners cannot throw into C).
//
// The destructor removes the listener (dds_set_listener waits for a running
// callback to return) before `on_data` is destroyed; destroy it before the
// state `on_data` uses.
//
// `on_liveliness` (optional) is called for each change of the liveliness of
// the reader's matched writers, with that change's status (Cyclone resets the
// change counts after each call): status.last_publication_handle is the
// writer that changed, alive_count_change < 0 one that lapsed or left while
// alive. It runs on whichever Cyclone thread saw the change (lease expiry,
// discovery, receive) and must only record the change: take no lock the
// node holds while it calls into DDS. An empty `on_data` installs no
// data-available callback (a waitset reads the samples).
class DataListener {
 public:
  using LivelinessFn = std::function<void(const dds_liveliness_changed_status_t&)>;
  DataListener(dds_entity_t reader, std::function<void()> on_data, LivelinessFn on_liveliness = {});
  ~DataListener();
  DataListener(const DataListener&) = delete;
  DataListener& operator=(const DataListener&) = delete;

  // The first exception `on_data` threw (then cleared), or null.
  std::exception_ptr TakeError();

 private:
  static void Trampoline(dds_entity_t reader, void* arg);
  static void LivelinessTrampoline(dds_entity_t reader, dds_liveliness_changed_status_t status,
                                   void* arg);

  dds_entity_t reader_;
  std::function<void()> on_data_;
  LivelinessFn on_liveliness_;
  std::mutex error_mutex_;
  std::exception_ptr error_;
};

// The writers of a reader whose liveliness lapsed, recorded by a
// DataListener's liveliness callback (Recorder(), on any Cyclone thread) and
// taken by the node's thread (Take()), one change at a time. Bounded:
// beyond `capacity` changes between two takes (a stranger's flood of
// short-lived writers) the rest are not recorded. Which changes count:
//   kLapsed          a writer that lost its liveliness (not_alive up): a
//                    crashed or stopped process;
//   kLapsedOrLeft    that, or a writer that left while alive (alive down).
class LapsedWriters {
 public:
  enum class Count { kLapsed, kLapsedOrLeft };
  LapsedWriters(std::size_t capacity, Count count) : capacity_(capacity), count_(count) {}
  LapsedWriters(const LapsedWriters&) = delete;
  LapsedWriters& operator=(const LapsedWriters&) = delete;

  // The callback to pass as DataListener's `on_liveliness` (this must
  // outlive the listener).
  DataListener::LivelinessFn Recorder();
  // The writers recorded since the last call, oldest first (no lock when
  // there are none); valid until the next call.
  const std::vector<dds_instance_handle_t>& Take();

 private:
  std::size_t capacity_;
  Count count_;
  std::mutex mutex_;                            // guards pending_
  std::vector<dds_instance_handle_t> pending_;  // recorded, not taken yet
  std::atomic<bool> has_pending_{false};
  std::vector<dds_instance_handle_t> taken_;  // Take()'s batch
};

// Marks a thread as inside a callback, so that a synchronous re-entry (a
// write delivered to the same process's reader, see above) can tell and
// return at once. One flag per thread, shared by every guard.
class ReentryGuard {
 public:
  ReentryGuard() : entered_(!active_) { active_ = true; }
  ~ReentryGuard() {
    if (entered_) active_ = false;
  }
  ReentryGuard(const ReentryGuard&) = delete;
  ReentryGuard& operator=(const ReentryGuard&) = delete;
  // False when this thread was already inside a guarded section.
  bool entered() const noexcept { return entered_; }

 private:
  static thread_local bool active_;
  bool entered_;
};

}  // namespace formation::dds
