// DataListener: a data-available listener on a reader (dds_create_listener,
// dds_lset_data_available, dds_set_listener), for the per-step topics of a
// lockstep run.
#pragma once

#include <dds/dds.h>

#include <exception>
#include <functional>
#include <mutex>

namespace formation::transport {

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
class DataListener {
 public:
  DataListener(dds_entity_t reader, std::function<void()> on_data);
  ~DataListener();
  DataListener(const DataListener&) = delete;
  DataListener& operator=(const DataListener&) = delete;

  // The first exception `on_data` threw (then cleared), or null.
  std::exception_ptr TakeError();

 private:
  static void Trampoline(dds_entity_t reader, void* arg);

  dds_entity_t reader_;
  std::function<void()> on_data_;
  std::mutex error_mutex_;
  std::exception_ptr error_;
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

}  // namespace formation::transport
