// Typed data writer.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <string>

#include "formation_dds/duration.hpp"
#include "formation_dds/endpoint.hpp"
#include "formation_dds/entity.hpp"
#include "formation_dds/error.hpp"
#include "formation_dds/participant.hpp"
#include "formation_dds/qos_object.hpp"
#include "formation_dds/topic.hpp"

namespace formation::dds {

// A data writer of T on a Topic<T> (dds_create_writer on the participant).
template <class T>
class Writer {
 public:
  // `qos` should be the topic's profile (qos.hpp).
  Writer(const Participant& participant, const Topic<T>& topic, const Qos& qos)
      : Writer(participant, topic, qos.get()) {}
  // QoS inherited from the topic's QoS (Cyclone merges the topic QoS in).
  Writer(const Participant& participant, const Topic<T>& topic)
      : Writer(participant, topic, nullptr) {}

  // dds_write. With the KEEP_LAST profiles this does not block on history.
  void Write(const T& sample) { Check(dds_write(Handle(), &sample), "dds_write", topic_name_); }
  // dds_dispose of the instance whose key fields are those of `key_sample`;
  // readers then see the instance NOT_ALIVE_DISPOSED (valid_data = false).
  void Dispose(const T& key_sample) {
    Check(dds_dispose(Handle(), &key_sample), "dds_dispose", topic_name_);
  }
  // dds_unregister_instance: this writer stops updating the instance. With
  // the default writer_data_lifecycle (autodispose_unregistered_instances =
  // true) this also disposes it (readers see NOT_ALIVE_DISPOSED); with
  // autodispose false readers see NOT_ALIVE_NO_WRITERS once no writer is left,
  // as after a crash. Deleting the writer unregisters all its instances.
  void Unregister(const T& key_sample) {
    Check(dds_unregister_instance(Handle(), &key_sample), "dds_unregister_instance", topic_name_);
  }

  // Number of currently matched readers (publication matched status).
  uint32_t MatchedCount() const {
    return detail::MatchedCount(Handle(), detail::EndpointKind::kWriter);
  }
  // Waits until at least `count` readers are matched; false on timeout.
  // Matching is asymmetric: this writer seeing the reader does not mean the
  // reader has matched this writer yet (use the Ready barrier for that).
  bool WaitForMatched(uint32_t count, Duration timeout) const {
    return detail::WaitForMatched(Handle(), detail::EndpointKind::kWriter, count, timeout);
  }
  // dds_wait_for_acks: true once every matched reliable reader acknowledged
  // everything written so far, false on timeout (e.g. before a clean exit).
  bool WaitForAcks(Duration timeout) const {
    const dds_return_t rc = dds_wait_for_acks(Handle(), ToDdsDuration(timeout));
    if (rc == DDS_RETCODE_TIMEOUT) return false;
    Check(rc, "dds_wait_for_acks", topic_name_);
    return true;
  }
  // Readers whose requested QoS this writer cannot satisfy (why a
  // WaitForMatched times out with a peer present). Resets the change counts.
  dds_offered_incompatible_qos_status_t IncompatibleQos() const {
    dds_offered_incompatible_qos_status_t s{};
    Check(dds_get_offered_incompatible_qos_status(Handle(), &s),
          "dds_get_offered_incompatible_qos_status", topic_name_);
    return s;
  }

  dds_entity_t Handle() const noexcept { return entity_.Handle(); }
  const Entity& entity() const noexcept { return entity_; }
  const std::string& TopicName() const noexcept { return topic_name_; }

 private:
  Writer(const Participant& participant, const Topic<T>& topic, const dds_qos_t* qos)
      : topic_name_(topic.Name()),
        entity_(static_cast<dds_entity_t>(
            Check(dds_create_writer(participant.Handle(), topic.Handle(), qos, nullptr),
                  "dds_create_writer", topic_name_))) {}

  std::string topic_name_;
  Entity entity_;
};

}  // namespace formation::dds
