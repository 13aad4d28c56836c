// The type <-> descriptor <-> name <-> QoS map.
#pragma once

#include "formation.h"
#include "formation_dds/topic.hpp"
#include "formation_transport/qos.hpp"
#include "formation_transport/topic_names.hpp"

namespace formation::transport {

// TopicTraits<T>: kName, Descriptor() and DefaultQos() (the qos:: profile with
// default arguments) of each message type. Used by MakeTopic<T>(participant).
template <class T>
struct TopicTraits;

template <>
struct TopicTraits<formation_msgs_WorldTick> {
  static constexpr std::string_view kName = kWorldTickTopic;
  static const dds_topic_descriptor_t& Descriptor() { return formation_msgs_WorldTick_desc; }
  static dds::Qos DefaultQos() { return qos::WorldTick(); }
};

template <>
struct TopicTraits<formation_msgs_RobotOutput> {
  static constexpr std::string_view kName = kRobotOutputTopic;
  static const dds_topic_descriptor_t& Descriptor() { return formation_msgs_RobotOutput_desc; }
  static dds::Qos DefaultQos() { return qos::RobotOutput(); }
};

template <>
struct TopicTraits<formation_msgs_ObstacleSet> {
  static constexpr std::string_view kName = kObstaclesTopic;
  static const dds_topic_descriptor_t& Descriptor() { return formation_msgs_ObstacleSet_desc; }
  static dds::Qos DefaultQos() { return qos::ObstacleSet(); }
};

template <>
struct TopicTraits<formation_msgs_Mission> {
  static constexpr std::string_view kName = kMissionTopic;
  static const dds_topic_descriptor_t& Descriptor() { return formation_msgs_Mission_desc; }
  static dds::Qos DefaultQos() { return qos::Mission(); }
};

template <>
struct TopicTraits<formation_msgs_Ready> {
  static constexpr std::string_view kName = kReadyTopic;
  static const dds_topic_descriptor_t& Descriptor() { return formation_msgs_Ready_desc; }
  static dds::Qos DefaultQos() { return qos::Ready(); }
};

template <>
struct TopicTraits<formation_msgs_RobotFailure> {
  static constexpr std::string_view kName = kRobotFailureTopic;
  static const dds_topic_descriptor_t& Descriptor() { return formation_msgs_RobotFailure_desc; }
  static dds::Qos DefaultQos() { return qos::RobotFailure(); }
};

// The topic of message type T with its standard name (topics.hpp) and, unless
// given, its default QoS profile (qos.hpp).
template <class T>
dds::Topic<T> MakeTopic(const dds::Participant& participant,
                        const dds::Qos& qos = TopicTraits<T>::DefaultQos()) {
  return dds::Topic<T>(participant, TopicTraits<T>::kName, TopicTraits<T>::Descriptor(), qos);
}

}  // namespace formation::transport
