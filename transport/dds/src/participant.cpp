#include "formation_dds/participant.hpp"

#include <string>

#include "formation_dds/error.hpp"

namespace formation::dds {
namespace {

dds_entity_t Create(dds_domainid_t domain_id, const dds_qos_t* qos) {
  const std::string what = "dds_create_participant(domain " + std::to_string(domain_id) + ")";
  return static_cast<dds_entity_t>(Check(dds_create_participant(domain_id, qos, nullptr), what));
}

}  // namespace

Participant::Participant(dds_domainid_t domain_id)
    : entity_(Create(domain_id, nullptr)), domain_id_(domain_id) {}

Participant::Participant(dds_domainid_t domain_id, const Qos& qos)
    : entity_(Create(domain_id, qos.get())), domain_id_(domain_id) {}

}  // namespace formation::dds
