// What the built-in topics DCPSParticipant, DCPSPublication and
// DCPSSubscription say about a domain: every participant (with Cyclone's
// __Hostname / __ProcessName / __Pid properties where present) and every
// application writer and reader, with topic, type name and QoS. Works for any
// DDS application on the domain, not only this project's.
#pragma once

#include <dds/dds.h>

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common.hpp"
#include "formation_dds/entity.hpp"
#include "formation_dds/participant.hpp"
#include "formation_dds/waitset.hpp"
#include "formation_transport/qos.hpp"

namespace formation::spy {

struct ParticipantInfo {
  std::string key;   ///< GUID (GuidString)
  std::string host;  ///< __Hostname, or "" if the peer does not send it
  std::string process;
  std::optional<long long> pid;
  std::map<std::string, std::string> properties;  ///< every QoS property
};

struct EndpointInfo {
  std::string key;              ///< GUID of the writer or reader
  std::string participant_key;  ///< GUID of its participant
  bool writer = false;
  std::string topic;
  std::string type;
  dds::Qos qos;
};

class Discovery {
 public:
  /// Creates the three built-in readers on `participant`.
  explicit Discovery(const dds::Participant& participant);

  /// Takes every pending built-in sample (new, changed and gone entities).
  void Poll();

  /// Read conditions (any state) on the three built-in readers, to attach
  /// to a waitset: they trigger while samples are pending.
  std::vector<dds_entity_t> Conditions() const;

  /// Live participants, by GUID (this process's own participant included:
  /// see SelfKey()).
  const std::map<std::string, ParticipantInfo>& participants() const { return participants_; }
  /// Live application writers and readers, by GUID.
  const std::map<std::string, EndpointInfo>& endpoints() const { return endpoints_; }
  const std::string& SelfKey() const { return self_key_; }

  /// The endpoints of one topic (not those of this process).
  std::vector<const EndpointInfo*> TopicEndpoints(const std::string& topic) const;
  /// "world_node[1234]@host" or the GUID if the participant is unknown.
  std::string Describe(const std::string& participant_key) const;

 private:
  std::string self_key_;
  dds::Entity participant_reader_;
  dds::Entity publication_reader_;
  dds::Entity subscription_reader_;
  std::vector<dds::ReadCondition> conditions_;
  std::map<std::string, ParticipantInfo> participants_;
  std::map<std::string, EndpointInfo> endpoints_;
};

}  // namespace formation::spy
