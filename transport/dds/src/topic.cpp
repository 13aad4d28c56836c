#include "formation_dds/topic.hpp"

#include <stdexcept>

#include "formation_dds/error.hpp"

namespace formation::dds::detail {

dds_entity_t CreateTopic(dds_entity_t participant, const dds_topic_descriptor_t& descriptor,
                         std::size_t sample_size, const std::string& name, const dds_qos_t* qos) {
  if (descriptor.m_size != sample_size) {
    throw std::invalid_argument("Topic '" + name + "': descriptor " + descriptor.m_typename +
                                " does not describe the C++ sample type (size " +
                                std::to_string(descriptor.m_size) +
                                " != " + std::to_string(sample_size) + ")");
  }
  return static_cast<dds_entity_t>(
      Check(dds_create_topic(participant, &descriptor, name.c_str(), qos, nullptr),
            "dds_create_topic", name));
}

}  // namespace formation::dds::detail
