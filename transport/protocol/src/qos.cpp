#include "formation_transport/qos.hpp"

#include <new>
#include <utility>

#include "formation_dds/error.hpp"

namespace formation::transport {
namespace {

// The policies every profile shares: reliable, KEEP_LAST depth, liveliness
// AUTOMATIC with `lease`, deadline `deadline`.
dds::Qos Base(int32_t depth, dds::Duration lease, dds::Duration deadline) {
  dds::Qos q;
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, dds::ToDdsDuration(qos::kMaxBlocking));
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, depth);
  dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC, dds::ToDdsDuration(lease));
  dds_qset_deadline(q.get(), dds::ToDdsDuration(deadline));
  return q;
}

dds::Qos Volatile(int32_t depth, dds::Duration lease, dds::Duration deadline) {
  dds::Qos q = Base(depth, lease, deadline);
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  return q;
}

// TRANSIENT_LOCAL is served from the writer's history; Cyclone sizes the part
// of it kept for late joiners from the durability-service history, so set it
// to the same KEEP_LAST depth explicitly.
dds::Qos TransientLocal(int32_t depth, dds::Duration lease = dds::kInfinite) {
  dds::Qos q = Base(depth, lease, dds::kInfinite);
  dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_durability_service(q.get(), 0, DDS_HISTORY_KEEP_LAST, depth, DDS_LENGTH_UNLIMITED,
                              DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  return q;
}

}  // namespace

namespace qos {

dds::Qos WorldTick(dds::Duration lease, dds::Duration deadline) {
  return Volatile(qos::kPassiveReaderDepth, lease, deadline);
}

dds::Qos RobotOutput(dds::Duration lease, dds::Duration deadline) {
  return Volatile(qos::kPassiveReaderDepth, lease, deadline);
}

dds::Qos ObstacleSet(dds::Duration lease) {
  return TransientLocal(1, lease);
}

dds::Qos Mission() {
  return TransientLocal(1);
}

dds::Qos Ready() {
  dds::Qos q = TransientLocal(1);
  dds_qset_resource_limits(q.get(), kMaxReadyInstances, kMaxReadyInstances, 1);
  return q;
}

dds::Qos RobotFailure() {
  dds::Qos q = TransientLocal(1);
  constexpr int32_t kMaxFailureInstances = 1024;  // the most robots a tick carries
  dds_qset_resource_limits(q.get(), kMaxFailureInstances, kMaxFailureInstances, 1);
  // The failure stays readable after its robot exits (no dispose then).
  dds_qset_writer_data_lifecycle(q.get(), false);
  return q;
}

namespace {
dds::Qos Deeper(dds::Qos q, int32_t instances) {
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, kHostileDepth);
  dds_qset_resource_limits(q.get(), kHostileDepth * instances, instances, kHostileDepth);
  return q;
}
}  // namespace

dds::Qos WorldTickReader(dds::Duration lease, dds::Duration deadline) {
  return Deeper(WorldTick(lease, deadline), 1);
}

dds::Qos RobotOutputReader(dds::Duration lease, dds::Duration deadline) {
  dds::Qos q = Deeper(RobotOutput(lease, deadline), kMaxOutputInstances);
  dds_qset_ignorelocal(q.get(), DDS_IGNORELOCAL_PARTICIPANT);
  return q;
}

dds::Qos ObstacleSetReader(dds::Duration lease) {
  return Deeper(ObstacleSet(lease), 1);
}

dds::Qos MissionReader() {
  return Deeper(Mission(), 1);
}

}  // namespace qos
}  // namespace formation::transport
