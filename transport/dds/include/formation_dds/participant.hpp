// Domain participant.
#pragma once

#include <dds/dds.h>

#include "formation_dds/entity.hpp"
#include "formation_dds/qos_object.hpp"

namespace formation::dds {

// A DDS domain participant (dds_create_participant). Cyclone reads its
// configuration (CYCLONEDDS_URI) when the first participant of a domain is
// created in the process: call ConfigureLoopbackIfUnset() (config.hpp) before.
//
// Deleting the participant (destructor or Delete()) deletes every entity
// created from it and tells peers at once (their instances become disposed /
// their liveliness changes), which is why nodes should delete it from their
// SIGINT/SIGTERM path rather than exit() with it alive.
class Participant {
 public:
  explicit Participant(dds_domainid_t domain_id);
  Participant(dds_domainid_t domain_id, const Qos& qos);

  dds_entity_t Handle() const noexcept { return entity_.Handle(); }
  dds_domainid_t DomainId() const noexcept { return domain_id_; }
  const Entity& entity() const noexcept { return entity_; }
  Entity& entity() noexcept { return entity_; }
  // dds_delete now (throws DdsError on failure). Children are deleted too.
  void Delete() { entity_.Delete(); }

 private:
  Entity entity_;
  dds_domainid_t domain_id_;
};

}  // namespace formation::dds
