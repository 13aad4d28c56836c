#include "formation_transport/hostile.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <vector>

#include "formation_dds/endpoint.hpp"
#include "formation_dds/error.hpp"
#include "formation_transport/convert.hpp"

namespace formation::transport {

// ---- WriterDirectory ------------------------------------------------------------

std::optional<ParticipantKey> WriterDirectory::Lookup(dds_entity_t reader,
                                                      dds_instance_handle_t publication) {
  if (const auto it = cache_.find(publication); it != cache_.end()) return it->second;
  dds_builtintopic_endpoint_t* data = dds_get_matched_publication_data(reader, publication);
  if (data == nullptr) return std::nullopt;
  ParticipantKey key;
  static_assert(sizeof(key) == sizeof(data->participant_key.v));
  std::memcpy(key.data(), data->participant_key.v, key.size());
  dds_builtintopic_free_endpoint(data);
  if (cache_.size() >= kMaxCached) cache_.clear();
  cache_.emplace(publication, key);
  return key;
}

std::set<ParticipantKey> WriterDirectory::MatchedParticipants(dds_entity_t reader) {
  const std::vector<dds::ParticipantGuid> keys = dds::MatchedPublicationParticipants(reader);
  return {keys.begin(), keys.end()};
}

std::set<ParticipantKey> WriterDirectory::MatchedSubscribers(dds_entity_t writer) {
  const std::vector<dds::ParticipantGuid> keys = dds::MatchedSubscriptionParticipants(writer);
  return {keys.begin(), keys.end()};
}

// ---- SampleFilterBase -------------------------------------------------------------

void SampleFilterBase::Deny(dds_instance_handle_t publication) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (denied_.size() < kMaxDenied) denied_.insert(publication);
}

bool SampleFilterBase::Denied(dds_instance_handle_t publication) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return denied_.count(publication) > 0;
}

void SampleFilterBase::Install(dds_entity_t topic) {
  dds_topic_filter filter{};
  if (ChecksContent()) {
    filter.mode = DDS_TOPIC_FILTER_SAMPLE_SAMPLEINFO_ARG;
    filter.f.sample_sampleinfo_arg = &SampleFilterBase::Accept;
  } else {
    filter.mode = DDS_TOPIC_FILTER_SAMPLEINFO_ARG;
    filter.f.sampleinfo_arg = &SampleFilterBase::AcceptWriter;
  }
  filter.arg = this;
  dds::Check(dds_set_topic_filter_extended(topic, &filter), "dds_set_topic_filter_extended",
             topic_name_);
}

bool SampleFilterBase::WriterAllowed(const dds_sample_info_t* info) {
  // A write through a filtered topic passes an all-zero info (handle 0): our
  // own writers never use the filtered topic, but let such a sample through
  // to the content check only.
  if (info != nullptr && info->publication_handle != 0 && Denied(info->publication_handle)) {
    log_.Count(topic_name_, kImpostor);
    return false;
  }
  return true;
}

bool SampleFilterBase::AcceptWriter(const dds_sample_info_t* info, void* arg) {
  return static_cast<SampleFilterBase*>(arg)->WriterAllowed(info);
}

bool SampleFilterBase::Accept(const void* sample, const dds_sample_info_t* info, void* arg) {
  auto* self = static_cast<SampleFilterBase*>(arg);
  if (!self->WriterAllowed(info)) return false;
  if (info != nullptr && !info->valid_data) return true;  // dispose / unregister: key only
  const ContentVerdict verdict = self->CheckSample(sample);
  if (verdict.ok()) return true;
  self->log_.Count(self->topic_name_, verdict.reason);
  return false;
}

std::function<ContentVerdict(const formation_msgs_RobotOutput&)> RobotOutputCheck(
    const Scenario& scenario, bool finite) {
  std::set<int> ids;
  for (const RobotSpec& r : scenario.robots) ids.insert(r.id);
  return [ids = std::move(ids), finite](const formation_msgs_RobotOutput& o) {
    const ContentVerdict verdict = CheckRobotOutput(o, finite);
    if (verdict.ok() && !ids.count(o.robot_id)) return Malformed(kUnknownRobot);
    return verdict;
  };
}

std::function<ContentVerdict(const formation_msgs_WorldTick&)> WorldTickCheck(
    const Scenario& scenario, bool finite) {
  std::vector<int> sorted_ids;
  for (const RobotSpec& r : scenario.robots) sorted_ids.push_back(r.id);
  std::sort(sorted_ids.begin(), sorted_ids.end());
  return [sorted_ids = std::move(sorted_ids), finite](const formation_msgs_WorldTick& t) {
    const ContentVerdict verdict = CheckWorldTick(t, finite);
    return verdict.ok() ? CheckRelayedStates(t, sorted_ids) : verdict;
  };
}

}  // namespace formation::transport
