// "formation/run_control" (RunControl, no key): the run's pause, step and
// pace, written by the live-view bridge and read by the world
// (docs/viewer.md#run-control). Kept apart from topics.hpp and qos.hpp: only
// the world and the bridge use it.
#pragma once

#include <dds/dds.h>

#include <cmath>
#include <string>
#include <string_view>

#include "formation.h"
#include "formation_dds/duration.hpp"
#include "formation_dds/topic.hpp"
#include "formation_transport/qos.hpp"
#include "formation_transport/topics.hpp"

namespace formation::transport {

// kRunControlTopic and kBridgeNode (the name the bridge announces on the
// start-up barrier; the world takes run_control samples only from the
// participant bound to it) are in topic_names.hpp, with the other names.

namespace qos {
/// RELIABLE + TRANSIENT_LOCAL, KEEP_LAST 1 (writer): a state, the latest
/// sample is all that counts, and a world that starts after the bridge
/// still gets it. No lease (the bridge's liveliness is not watched).
inline dds::Qos RunControl() {
  dds::Qos q;
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, dds::ToDdsDuration(kMaxBlocking));
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_durability_service(q.get(), 0, DDS_HISTORY_KEEP_LAST, 1, DDS_LENGTH_UNLIMITED,
                              DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  return q;
}
/// The world's reader: KEEP_LAST kHostileDepth, so that a burst of an
/// outsider's samples does not push the bridge's out before it is taken.
inline dds::Qos RunControlReader() {
  dds::Qos q = RunControl();
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, kHostileDepth);
  return q;
}
}  // namespace qos

template <>
struct TopicTraits<formation_msgs_RunControl> {
  static constexpr std::string_view kName = kRunControlTopic;
  static const dds_topic_descriptor_t& Descriptor() { return formation_msgs_RunControl_desc; }
  static dds::Qos DefaultQos() { return qos::RunControl(); }
};

/// The content check of a RunControl sample ("" if valid): a finite pace,
/// a non-negative step count.
inline std::string CheckRunControl(const formation_msgs_RunControl& c) {
  if (!std::isfinite(c.pace)) return "run_control.pace: not finite";
  if (c.steps < 0) return "run_control.steps: negative";
  return "";
}

}  // namespace formation::transport
