#include "formation_dds/listener.hpp"

#include <new>
#include <utility>

#include "formation_dds/error.hpp"

namespace formation::dds {

thread_local bool ReentryGuard::active_ = false;

DataListener::DataListener(dds_entity_t reader, std::function<void()> on_data,
                           LivelinessFn on_liveliness)
    : reader_(reader), on_data_(std::move(on_data)), on_liveliness_(std::move(on_liveliness)) {
  dds_listener_t* listener = dds_create_listener(this);
  if (listener == nullptr) throw std::bad_alloc();
  if (on_data_) dds_lset_data_available(listener, &DataListener::Trampoline);
  if (on_liveliness_) dds_lset_liveliness_changed(listener, &DataListener::LivelinessTrampoline);
  const dds_return_t rc = dds_set_listener(reader_, listener);
  dds_delete_listener(listener);  // dds_set_listener copies it
  Check(rc, "dds_set_listener");
}

DataListener::~DataListener() {
  // Waits for a callback in progress; a reader already deleted returns an
  // error, which changes nothing here.
  (void)dds_set_listener(reader_, nullptr);
}

std::exception_ptr DataListener::TakeError() {
  std::lock_guard<std::mutex> lock(error_mutex_);
  return std::exchange(error_, nullptr);
}

void DataListener::Trampoline(dds_entity_t, void* arg) {
  auto* self = static_cast<DataListener*>(arg);
  try {
    self->on_data_();
  } catch (...) {
    std::lock_guard<std::mutex> lock(self->error_mutex_);
    if (!self->error_) self->error_ = std::current_exception();
  }
}

void DataListener::LivelinessTrampoline(dds_entity_t, const dds_liveliness_changed_status_t status,
                                        void* arg) {
  auto* self = static_cast<DataListener*>(arg);
  try {
    self->on_liveliness_(status);
  } catch (...) {
    std::lock_guard<std::mutex> lock(self->error_mutex_);
    if (!self->error_) self->error_ = std::current_exception();
  }
}

DataListener::LivelinessFn LapsedWriters::Recorder() {
  return [this](const dds_liveliness_changed_status_t& change) {
    const bool lapsed = change.not_alive_count_change > 0;
    const bool left = change.alive_count_change < 0;
    if (!lapsed && !(left && count_ == Count::kLapsedOrLeft)) return;
    const std::lock_guard<std::mutex> lock(mutex_);
    if (pending_.size() < capacity_) pending_.push_back(change.last_publication_handle);
    has_pending_.store(true, std::memory_order_release);
  };
}

const std::vector<dds_instance_handle_t>& LapsedWriters::Take() {
  taken_.clear();
  if (!has_pending_.load(std::memory_order_acquire)) return taken_;
  const std::lock_guard<std::mutex> lock(mutex_);
  taken_.swap(pending_);
  has_pending_.store(false, std::memory_order_relaxed);
  return taken_;
}

}  // namespace formation::dds
