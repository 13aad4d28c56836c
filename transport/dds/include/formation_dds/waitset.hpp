// WaitSet, GuardCondition and ReadCondition.
#pragma once

#include <dds/dds.h>

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <span>

#include "formation_dds/duration.hpp"
#include "formation_dds/entity.hpp"
#include "formation_dds/participant.hpp"

namespace formation::dds {

// A condition that the application triggers itself (dds_create_guardcondition),
// e.g. from a shutdown path to wake a thread blocked in WaitSet::Wait.
class GuardCondition {
 public:
  explicit GuardCondition(const Participant& participant);

  // dds_set_guardcondition: triggered = true wakes every waitset it is attached to.
  void Set(bool triggered = true);
  // dds_read_guardcondition: the current state.
  bool Read() const;
  // dds_take_guardcondition: the current state, and resets it to false.
  bool Take();

  dds_entity_t Handle() const noexcept { return entity_.Handle(); }

 private:
  Entity entity_;
};

// A read condition on a reader (dds_create_readcondition): triggered while
// the reader holds samples matching `mask` (sample/view/instance states).
// With DDS_ANY_STATE it stays triggered until the samples are taken, so
// consume with Reader::Take(condition, ...), not with a read.
class ReadCondition {
 public:
  ReadCondition(dds_entity_t reader, uint32_t mask);
  // From a Reader<T> (anything with Handle()).
  template <class R>
  requires requires(const R& r) {
    { r.Handle() } -> std::convertible_to<dds_entity_t>;
  }
  explicit ReadCondition(const R& reader, uint32_t mask = DDS_ANY_STATE)
      : ReadCondition(reader.Handle(), mask) {}

  uint32_t Mask() const noexcept { return mask_; }
  dds_entity_t Handle() const noexcept { return entity_.Handle(); }

 private:
  Entity entity_;
  uint32_t mask_;
};

// A waitset (dds_create_waitset). Entities attached with a tag make Wait()
// return when triggered: guard and read conditions when set / holding data,
// readers and writers when a status in their status mask changed. Deleting an
// attached entity detaches it automatically.
class WaitSet {
 public:
  explicit WaitSet(const Participant& participant);

  // dds_waitset_attach / dds_waitset_detach by raw handle or by wrapper.
  void Attach(dds_entity_t entity, dds_attach_t tag);
  void Detach(dds_entity_t entity);
  template <class E>
  void Attach(const E& entity, dds_attach_t tag) {
    Attach(entity.Handle(), tag);
  }
  template <class E>
  void Detach(const E& entity) {
    Detach(entity.Handle());
  }

  // dds_waitset_wait: blocks until an attached entity is triggered or the
  // timeout expires. Writes the tags of the triggered entities to `triggered`
  // (at most its size) and returns how many it wrote; 0 means timeout.
  std::size_t Wait(std::span<dds_attach_t> triggered, Duration timeout);
  // As above until an absolute dds_time_t (DDS_NEVER: no timeout).
  std::size_t WaitUntil(std::span<dds_attach_t> triggered, dds_time_t deadline);
  // True if something triggered, false on timeout.
  bool Wait(Duration timeout);

  dds_entity_t Handle() const noexcept { return entity_.Handle(); }

 private:
  Entity entity_;
};

}  // namespace formation::dds
