#include "formation_dds/config.hpp"

#include <cerrno>
#include <cstdlib>
#include <stdexcept>
#include <system_error>

namespace formation::dds {

std::string LoopbackConfigXml(int max_participants) {
  if (max_participants < 1 || max_participants > kMaxLoopbackParticipants) {
    throw std::invalid_argument("LoopbackConfigXml: max_participants must be in [1, " +
                                std::to_string(kMaxLoopbackParticipants) + "], got " +
                                std::to_string(max_participants));
  }
  // Keep in sync with transport/config/loopback.xml.
  std::string xml =
      "<CycloneDDS>"
      "<Domain Id=\"any\">"
      "<General>"
      "<Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
      "<AllowMulticast>false</AllowMulticast>"
      "</General>"
      "<Discovery>"
      "<ParticipantIndex>auto</ParticipantIndex>"
      "<MaxAutoParticipantIndex>";
  xml += std::to_string(max_participants - 1);
  xml +=
      "</MaxAutoParticipantIndex>"
      "<Peers><Peer Address=\"127.0.0.1\"/></Peers>"
      "<EnableTopicDiscoveryEndpoints>true</EnableTopicDiscoveryEndpoints>"
      "</Discovery>"
      "<Tracing><Verbosity>warning</Verbosity><OutputFile>stderr</OutputFile></Tracing>"
      "</Domain>"
      "</CycloneDDS>";
  return xml;
}

bool ConfigureLoopbackIfUnset(int max_participants) {
  const char* current = std::getenv("CYCLONEDDS_URI");
  if (current != nullptr && *current != '\0') return false;
  const std::string xml = LoopbackConfigXml(max_participants);
  if (setenv("CYCLONEDDS_URI", xml.c_str(), 1) != 0) {
    throw std::system_error(errno, std::generic_category(), "setenv(CYCLONEDDS_URI)");
  }
  return true;
}

}  // namespace formation::dds
