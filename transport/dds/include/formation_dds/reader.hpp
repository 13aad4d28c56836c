// Typed data reader with a preallocated sample buffer.
#pragma once

#include <dds/dds.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "formation_dds/duration.hpp"
#include "formation_dds/endpoint.hpp"
#include "formation_dds/entity.hpp"
#include "formation_dds/error.hpp"
#include "formation_dds/participant.hpp"
#include "formation_dds/qos_object.hpp"
#include "formation_dds/topic.hpp"
#include "formation_dds/waitset.hpp"

namespace formation::dds {

// Sample-info helpers.
inline bool IsAlive(const dds_sample_info_t& info) noexcept {
  return info.instance_state == DDS_IST_ALIVE;
}
inline bool IsDisposed(const dds_sample_info_t& info) noexcept {
  return info.instance_state == DDS_IST_NOT_ALIVE_DISPOSED;
}
inline bool IsNoWriters(const dds_sample_info_t& info) noexcept {
  return info.instance_state == DDS_IST_NOT_ALIVE_NO_WRITERS;
}
// "alive", "disposed", "no_writers" (for logs).
std::string_view InstanceStateName(dds_instance_state_t state) noexcept;

namespace detail {

// N application-owned samples, their pointer array and sample infos, for the
// copying (non-loan) dds_take: Cyclone deserializes into these samples, and
// reuses a sample's sequence buffers when they are large enough (so after the
// first takes there is no allocation per take). The contents are freed with
// dds_sample_free(DDS_FREE_CONTENTS) on destruction.
//
// dds_return_loan must NOT be called on this buffer: for a buffer that is not
// the reader's own loan, Cyclone 0.10 frees the samples themselves
// (DDS_FREE_ALL), which here would free memory it did not allocate.
template <class T>
class SampleBuffer {
 public:
  SampleBuffer(std::size_t capacity, const dds_topic_descriptor_t& descriptor)
      : samples_(capacity > 0 ? new T[capacity]() : nullptr),
        pointers_(capacity),
        infos_(capacity),
        descriptor_(&descriptor) {
    if (capacity == 0 || capacity > UINT32_MAX) {
      throw std::invalid_argument("Reader: sample buffer capacity must be in [1, 2^32)");
    }
    for (std::size_t i = 0; i < capacity; ++i) pointers_[i] = &samples_[i];
  }
  ~SampleBuffer() { FreeContents(); }
  SampleBuffer(const SampleBuffer&) = delete;
  SampleBuffer& operator=(const SampleBuffer&) = delete;
  SampleBuffer(SampleBuffer&&) noexcept = default;
  SampleBuffer& operator=(SampleBuffer&& other) noexcept {
    if (this != &other) {
      FreeContents();
      samples_ = std::move(other.samples_);
      pointers_ = std::move(other.pointers_);
      infos_ = std::move(other.infos_);
      descriptor_ = other.descriptor_;
    }
    return *this;
  }

  std::size_t Capacity() const noexcept { return pointers_.size(); }
  void** Pointers() noexcept { return pointers_.data(); }
  dds_sample_info_t* Infos() noexcept { return infos_.data(); }
  const T& Sample(std::size_t i) const noexcept { return samples_[i]; }
  const dds_sample_info_t& Info(std::size_t i) const noexcept { return infos_[i]; }

 private:
  void FreeContents() noexcept {
    if (!samples_) return;
    for (std::size_t i = 0; i < pointers_.size(); ++i) {
      dds_sample_free(&samples_[i], descriptor_, DDS_FREE_CONTENTS);
    }
    samples_.reset();
  }

  std::unique_ptr<T[]> samples_;
  std::vector<void*> pointers_;
  std::vector<dds_sample_info_t> infos_;
  const dds_topic_descriptor_t* descriptor_;
};

}  // namespace detail

// A data reader of T on a Topic<T> (dds_create_reader on the participant).
//
// Dead-writer detection, two complementary views:
//   - Take(): when the last live writer of an instance goes away, the reader
//     gets a sample with valid_data = false, carrying the key (e.g. robot_id)
//     of that instance, and a NOT_ALIVE instance_state. With the writers'
//     default writer_data_lifecycle (autodispose) that state is
//     NOT_ALIVE_DISPOSED for a dispose, a graceful exit (writer/participant
//     deleted) and a crash alike (measured: kill -9 of a robot with a 300 ms
//     lease, DISPOSED after 0.30 s); NOT_ALIVE_NO_WRITERS only comes from
//     writers with autodispose off. Treat any !IsAlive(info) as "gone".
//   - Liveliness() / AliveWriterCount(): tells a crash from a goodbye. A
//     crashed (or stopped) writer first loses liveliness (alive_count down,
//     not_alive_count up) but stays matched until its participant lease
//     expires (default 10 s); a deleted writer is unmatched at once.
// To wake a waitset on liveliness changes, attach the reader itself with
// entity().SetStatusMask(DDS_LIVELINESS_CHANGED_STATUS | ...) or rely on the
// read condition seeing the state-change samples.
template <class T>
class Reader {
 public:
  // Samples taken per dds_take call (Take() loops until the reader is empty).
  static constexpr std::size_t kDefaultBatch = 16;

  // `qos` should be the topic's profile (qos.hpp).
  Reader(const Participant& participant, const Topic<T>& topic, const Qos& qos,
         std::size_t batch = kDefaultBatch)
      : Reader(participant, topic, qos.get(), batch) {}
  // QoS inherited from the topic's QoS.
  Reader(const Participant& participant, const Topic<T>& topic, std::size_t batch = kDefaultBatch)
      : Reader(participant, topic, nullptr, batch) {}

  // Takes every sample matching `mask` (default: all) and calls
  // on_sample(const T& sample, const dds_sample_info_t& info) for each, in
  // Cyclone's order (per instance, oldest first). Returns the number of
  // samples passed on. When info.valid_data is false the sample is a state
  // change (dispose / no writers): only its key fields are meaningful, the
  // others hold stale values. The references are valid only during the call.
  // on_sample must not call Take on the same reader (throws std::logic_error);
  // if it throws, the rest of the current batch is lost.
  template <class F>
  std::size_t Take(F&& on_sample, uint32_t mask = DDS_ANY_STATE) {
    return TakeFrom(Handle(), mask, on_sample);
  }
  // As Take, restricted to the samples of a ReadCondition on this reader.
  template <class F>
  std::size_t Take(const ReadCondition& condition, F&& on_sample) {
    return TakeFrom(condition.Handle(), 0, on_sample);
  }

  // Number of currently matched writers (subscription matched status).
  uint32_t MatchedCount() const {
    return detail::MatchedCount(Handle(), detail::EndpointKind::kReader);
  }
  // Waits until at least `count` writers are matched; false on timeout.
  bool WaitForMatched(uint32_t count, Duration timeout) const {
    return detail::WaitForMatched(Handle(), detail::EndpointKind::kReader, count, timeout);
  }

  // dds_get_liveliness_changed_status: alive_count / not_alive_count of the
  // matched writers, their change since the previous call (reset by this
  // call) and the handle of the last writer whose liveliness changed.
  dds_liveliness_changed_status_t Liveliness() const {
    dds_liveliness_changed_status_t s{};
    Check(dds_get_liveliness_changed_status(Handle(), &s), "dds_get_liveliness_changed_status",
          topic_name_);
    return s;
  }
  // Matched writers that are currently alive.
  uint32_t AliveWriterCount() const { return Liveliness().alive_count; }
  // Deadline misses (only with a finite deadline in the QoS). Resets the change count.
  dds_requested_deadline_missed_status_t DeadlineMissed() const {
    dds_requested_deadline_missed_status_t s{};
    Check(dds_get_requested_deadline_missed_status(Handle(), &s),
          "dds_get_requested_deadline_missed_status", topic_name_);
    return s;
  }
  // Writers whose offered QoS does not satisfy this reader (why a
  // WaitForMatched times out with a peer present). Resets the change count.
  dds_requested_incompatible_qos_status_t IncompatibleQos() const {
    dds_requested_incompatible_qos_status_t s{};
    Check(dds_get_requested_incompatible_qos_status(Handle(), &s),
          "dds_get_requested_incompatible_qos_status", topic_name_);
    return s;
  }

  dds_entity_t Handle() const noexcept { return entity_.Handle(); }
  const Entity& entity() const noexcept { return entity_; }
  Entity& entity() noexcept { return entity_; }
  const std::string& TopicName() const noexcept { return topic_name_; }

 private:
  Reader(const Participant& participant, const Topic<T>& topic, const dds_qos_t* qos,
         std::size_t batch)
      : topic_name_(topic.Name()),
        buffer_(batch, topic.Descriptor()),
        entity_(static_cast<dds_entity_t>(
            Check(dds_create_reader(participant.Handle(), topic.Handle(), qos, nullptr),
                  "dds_create_reader", topic_name_))) {}

  // mask == 0: plain dds_take (used for conditions, which carry their own mask).
  template <class F>
  std::size_t TakeFrom(dds_entity_t source, uint32_t mask, F& on_sample) {
    if (in_take_) throw std::logic_error("Reader::Take called from its own callback");
    in_take_ = true;
    struct Reset {
      bool& flag;
      ~Reset() { flag = false; }
    } reset{in_take_};

    const std::size_t capacity = buffer_.Capacity();
    const auto max_samples = static_cast<uint32_t>(capacity);
    std::size_t total = 0;
    for (;;) {
      const dds_return_t n =
          mask == 0 ? dds_take(source, buffer_.Pointers(), buffer_.Infos(), capacity, max_samples)
                    : dds_take_mask(source, buffer_.Pointers(), buffer_.Infos(), capacity,
                                    max_samples, mask);
      Check(n, "dds_take", topic_name_);
      const auto taken = static_cast<std::size_t>(n);
      for (std::size_t i = 0; i < taken; ++i) on_sample(buffer_.Sample(i), buffer_.Info(i));
      total += taken;
      if (taken < capacity) return total;
    }
  }

  std::string topic_name_;
  detail::SampleBuffer<T> buffer_;
  bool in_take_ = false;
  Entity entity_;
};

}  // namespace formation::dds
