#include "formation_transport/hostile.hpp"

#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstring>
#include <vector>

#include "formation_transport/convert.hpp"
#include "formation_transport/error.hpp"

namespace formation::transport {

std::string FormatKey(const ParticipantKey& key) {
  std::string out;
  char byte[3];
  for (std::uint8_t b : key) {
    std::snprintf(byte, sizeof byte, "%02x", b);
    out += byte;
  }
  return out;
}

// ---- RejectionLog -------------------------------------------------------------

void RejectionLog::Count(const std::string& topic, const std::string& reason,
                         const std::string& detail) {
  const auto now = std::chrono::steady_clock::now();
  long long count = 0, since = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Entry& e = entries_[{topic, reason}];
    ++e.count;
    const bool first = e.count == 1;
    if (!first && now - e.last_log < period_) return;
    since = e.count - e.logged;
    e.logged = e.count;
    e.last_log = now;
    count = e.count;
  }
  if (count == 1) {
    spdlog::warn(
        "{}: rejected a sample ({}){}{}; further ones are counted, logged at most once a second",
        topic, reason, detail.empty() ? "" : ": ", detail);
  } else {
    spdlog::warn("{}: rejected {} more samples ({}), {} in all", topic, since, reason, count);
  }
}

long long RejectionLog::Total() const {
  std::lock_guard<std::mutex> lock(mutex_);
  long long total = 0;
  for (const auto& [key, e] : entries_) total += e.count;
  return total;
}

long long RejectionLog::Get(const std::string& topic, const std::string& reason) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find({topic, reason});
  return it == entries_.end() ? 0 : it->second.count;
}

namespace {
// Reasons and topic names are our own constants, but escape anyway.
std::string Quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    out += c;
  }
  return out + "\"";
}
}  // namespace

std::string RejectionLog::Json() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string out = "{";
  std::string topic;
  for (const auto& [key, e] : entries_) {
    if (key.first != topic) {
      if (!topic.empty()) out += "}, ";
      topic = key.first;
      out += Quoted(topic) + ": {";
    } else {
      out += ", ";
    }
    out += Quoted(key.second) + ": " + std::to_string(e.count);
  }
  if (!topic.empty()) out += "}";
  return out + "}";
}

std::string RejectionLog::Summary() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (entries_.empty()) return "none";
  std::string out, topic;
  for (const auto& [key, e] : entries_) {
    if (key.first != topic) {
      if (!topic.empty()) out += "; ";
      topic = key.first;
      out += topic + ": ";
    } else {
      out += ", ";
    }
    out += key.second + " " + std::to_string(e.count);
  }
  return out;
}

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

namespace {

// Participant keys of the endpoints matched with `entity`: publications of a
// reader (subscriptions = false) or subscriptions of a writer.
std::set<ParticipantKey> MatchedKeys(dds_entity_t entity, bool subscriptions) {
  std::set<ParticipantKey> out;
  std::vector<dds_instance_handle_t> handles(64);
  for (;;) {
    const dds_return_t n =
        subscriptions ? dds_get_matched_subscriptions(entity, handles.data(), handles.size())
                      : dds_get_matched_publications(entity, handles.data(), handles.size());
    Check(n, subscriptions ? "dds_get_matched_subscriptions" : "dds_get_matched_publications");
    if (static_cast<std::size_t>(n) <= handles.size()) {
      handles.resize(static_cast<std::size_t>(n));
      break;
    }
    handles.resize(static_cast<std::size_t>(n));  // more than we had room for: again
  }
  for (dds_instance_handle_t h : handles) {
    dds_builtintopic_endpoint_t* data = subscriptions ? dds_get_matched_subscription_data(entity, h)
                                                      : dds_get_matched_publication_data(entity, h);
    if (data == nullptr) continue;  // unmatched in between
    ParticipantKey key;
    std::memcpy(key.data(), data->participant_key.v, key.size());
    dds_builtintopic_free_endpoint(data);
    out.insert(key);
  }
  return out;
}

}  // namespace

std::set<ParticipantKey> WriterDirectory::MatchedParticipants(dds_entity_t reader) {
  return MatchedKeys(reader, false);
}

std::set<ParticipantKey> WriterDirectory::MatchedSubscribers(dds_entity_t writer) {
  return MatchedKeys(writer, true);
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
  filter.mode = DDS_TOPIC_FILTER_SAMPLE_SAMPLEINFO_ARG;
  filter.f.sample_sampleinfo_arg = &SampleFilterBase::Accept;
  filter.arg = this;
  Check(dds_set_topic_filter_extended(topic, &filter), "dds_set_topic_filter_extended",
        topic_name_);
}

bool SampleFilterBase::Accept(const void* sample, const dds_sample_info_t* info, void* arg) {
  auto* self = static_cast<SampleFilterBase*>(arg);
  // A write through a filtered topic passes an all-zero info (handle 0): our
  // own writers never use the filtered topic, but let such a sample through
  // to the content check only.
  if (info != nullptr && info->publication_handle != 0 && self->Denied(info->publication_handle)) {
    self->log_.Count(self->topic_name_, kImpostor);
    return false;
  }
  if (info != nullptr && !info->valid_data) return true;  // dispose / unregister: key only
  const std::string why = self->CheckSample(sample);
  if (why.empty()) return true;
  self->log_.Count(self->topic_name_, why);
  return false;
}

std::function<std::string(const formation_msgs_RobotOutput&)> RobotOutputCheck(
    const Scenario& scenario) {
  std::set<int> ids;
  for (const RobotSpec& r : scenario.robots) ids.insert(r.id);
  return [ids = std::move(ids)](const formation_msgs_RobotOutput& o) {
    std::string why = CheckRobotOutput(o);
    if (why.empty() && !ids.count(o.robot_id)) why = kUnknownRobot;
    return why;
  };
}

}  // namespace formation::transport
