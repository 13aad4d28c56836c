#include "formation_dds/waitset.hpp"

#include <algorithm>

#include "formation_dds/error.hpp"

namespace formation::dds {

GuardCondition::GuardCondition(const Participant& participant)
    : entity_(static_cast<dds_entity_t>(
          Check(dds_create_guardcondition(participant.Handle()), "dds_create_guardcondition"))) {}

void GuardCondition::Set(bool triggered) {
  Check(dds_set_guardcondition(Handle(), triggered), "dds_set_guardcondition");
}

bool GuardCondition::Read() const {
  bool triggered = false;
  Check(dds_read_guardcondition(Handle(), &triggered), "dds_read_guardcondition");
  return triggered;
}

bool GuardCondition::Take() {
  bool triggered = false;
  Check(dds_take_guardcondition(Handle(), &triggered), "dds_take_guardcondition");
  return triggered;
}

ReadCondition::ReadCondition(dds_entity_t reader, uint32_t mask)
    : entity_(static_cast<dds_entity_t>(
          Check(dds_create_readcondition(reader, mask), "dds_create_readcondition"))),
      mask_(mask) {}

WaitSet::WaitSet(const Participant& participant)
    : entity_(static_cast<dds_entity_t>(
          Check(dds_create_waitset(participant.Handle()), "dds_create_waitset"))) {}

void WaitSet::Attach(dds_entity_t entity, dds_attach_t tag) {
  Check(dds_waitset_attach(Handle(), entity, tag), "dds_waitset_attach");
}

void WaitSet::Detach(dds_entity_t entity) {
  Check(dds_waitset_detach(Handle(), entity), "dds_waitset_detach");
}

std::size_t WaitSet::WaitUntil(std::span<dds_attach_t> triggered, dds_time_t deadline) {
  const dds_return_t n =
      Check(dds_waitset_wait_until(Handle(), triggered.data(), triggered.size(), deadline),
            "dds_waitset_wait_until");
  return std::min(static_cast<std::size_t>(n), triggered.size());
}

std::size_t WaitSet::Wait(std::span<dds_attach_t> triggered, Duration timeout) {
  return WaitUntil(triggered, DeadlineFromNow(timeout));
}

bool WaitSet::Wait(Duration timeout) {
  const dds_return_t n =
      Check(dds_waitset_wait_until(Handle(), nullptr, 0, DeadlineFromNow(timeout)),
            "dds_waitset_wait_until");
  return n > 0;
}

}  // namespace formation::dds
