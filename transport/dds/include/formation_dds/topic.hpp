// Typed topic.
#pragma once

#include <dds/dds.h>

#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>

#include "formation_dds/entity.hpp"
#include "formation_dds/participant.hpp"
#include "formation_dds/qos_object.hpp"

namespace formation::dds {

namespace detail {
// dds_create_topic after checking descriptor.m_size == sample_size (throws
// std::invalid_argument on a type/descriptor mix-up, DdsError on failure).
dds_entity_t CreateTopic(dds_entity_t participant, const dds_topic_descriptor_t& descriptor,
                         std::size_t sample_size, const std::string& name, const dds_qos_t* qos);
}  // namespace detail

// A topic of the idlc-generated C type T (e.g. formation_msgs_WorldTick) with
// its descriptor (formation_msgs_WorldTick_desc).
template <class T>
class Topic {
  static_assert(std::is_standard_layout_v<T>, "T must be an idlc-generated C struct");

 public:
  using Sample = T;

  Topic(const Participant& participant, std::string_view name,
        const dds_topic_descriptor_t& descriptor, const Qos& qos)
      : name_(name),
        descriptor_(&descriptor),
        entity_(
            detail::CreateTopic(participant.Handle(), descriptor, sizeof(T), name_, qos.get())) {}

  dds_entity_t Handle() const noexcept { return entity_.Handle(); }
  const std::string& Name() const noexcept { return name_; }
  const dds_topic_descriptor_t& Descriptor() const noexcept { return *descriptor_; }

 private:
  std::string name_;
  const dds_topic_descriptor_t* descriptor_;
  Entity entity_;
};

}  // namespace formation::dds
