#include "project_topics.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "codec.hpp"
#include "formation_dds/endpoint.hpp"
#include "formation_dds/reader.hpp"
#include "formation_dds/topic.hpp"
#include "formation_dds/writer.hpp"
#include "formation_transport/qos.hpp"
#include "formation_transport/topics.hpp"

namespace formation::spy {
namespace tp = formation::transport;
namespace dds = formation::dds;

const std::vector<TopicSpec>& ProjectTopics() {
  static const std::vector<TopicSpec> topics = {
      {tp::kWorldTickTopic, formation_msgs_WorldTick_desc.m_typename, false, true, false},
      {tp::kRobotOutputTopic, formation_msgs_RobotOutput_desc.m_typename, true, true, false},
      {tp::kObstaclesTopic, formation_msgs_ObstacleSet_desc.m_typename, false, false, true},
      {tp::kMissionTopic, formation_msgs_Mission_desc.m_typename, false, false, true},
      {tp::kReadyTopic, formation_msgs_Ready_desc.m_typename, true, true, true},
  };
  return topics;
}

const TopicSpec* FindProjectTopic(std::string_view name) {
  for (const TopicSpec& t : ProjectTopics()) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

std::string ProjectTopicNames() {
  std::string s;
  for (const TopicSpec& t : ProjectTopics()) {
    if (!s.empty()) s += ", ";
    s += t.name;
  }
  return s;
}

std::string RecordingFileName(std::string_view topic) {
  std::string s(topic);
  for (char& c : s) {
    if (c == '/') c = '_';
  }
  return s + ".jsonl";
}

namespace {

// The profile of message type T with a given writer lease (readers: infinite).
template <class T>
dds::Qos Profile(dds::Duration lease) {
  if constexpr (std::is_same_v<T, formation_msgs_WorldTick>)
    return tp::qos::WorldTick(lease);
  else if constexpr (std::is_same_v<T, formation_msgs_RobotOutput>)
    return tp::qos::RobotOutput(lease);
  else
    return tp::TopicTraits<T>::DefaultQos();
}

template <class T>
dds::Qos ReaderQos(const TopicSpec& spec, bool best_effort) {
  dds::Qos q = Profile<T>(dds::kInfinite);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC, DDS_INFINITY);
  dds_qset_deadline(q.get(), DDS_INFINITY);
  if (best_effort && !spec.transient_local)
    dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  return q;
}

// The profile, except for the volatile topics: KEEP_ALL history and a 10 s
// max_blocking_time, so that a replay at full speed never drops a sample a
// reliable reader has not acknowledged yet (a KEEP_LAST writer does: measured,
// 19 of 6000 ticks lost by an echo of a --rate 0 replay). Neither policy
// takes part in matching.
template <class T>
dds::Qos WriterQos(const TopicSpec& spec, dds::Duration lease) {
  dds::Qos q = Profile<T>(lease);
  if (!spec.transient_local) {
    dds_qset_history(q.get(), DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
    dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
  }
  return q;
}

template <class T>
class TypedTap final : public Tap {
 public:
  TypedTap(const dds::Participant& participant, const TopicSpec& spec, bool best_effort)
      : spec_(spec),
        topic_(tp::MakeTopic<T>(participant, Profile<T>(tp::qos::kDefaultLease))),
        reader_(participant, topic_, ReaderQos<T>(spec, best_effort), 64) {}

  const TopicSpec& spec() const override { return spec_; }
  dds_entity_t reader() const override { return reader_.Handle(); }
  std::size_t Take(const SampleFn& on_sample) override {
    return reader_.Take([&](const T& s, const dds_sample_info_t& info) {
      on_sample(info.valid_data ? ToJson(s) : KeyJson(s), info.valid_data, info);
    });
  }
  uint32_t MatchedWriters() const override { return reader_.MatchedCount(); }

 private:
  const TopicSpec& spec_;
  dds::Topic<T> topic_;
  dds::Reader<T> reader_;
};

template <class T>
class TypedPublisher final : public Publisher {
 public:
  TypedPublisher(const dds::Participant& participant, const TopicSpec& spec, dds::Duration lease)
      : spec_(spec),
        participant_(participant.Handle()),
        topic_(tp::MakeTopic<T>(participant, Profile<T>(lease))),
        writer_(participant, topic_, WriterQos<T>(spec, lease)) {}

  const TopicSpec& spec() const override { return spec_; }
  void Write(const Json& sample) override {
    FromJson(sample, owned_);
    writer_.Write(owned_.sample);
  }
  void Dispose(const Json& key) override {
    FromJson(key, owned_, /*key_only=*/true);
    writer_.Dispose(owned_.sample);
  }
  uint32_t MatchedRemoteReaders() const override {
    const dds::ParticipantGuid own = dds::GuidOf(participant_);
    const std::vector<dds::ParticipantGuid> readers =
        dds::MatchedSubscriptionParticipants(writer_.Handle());
    return static_cast<uint32_t>(std::count_if(
        readers.begin(), readers.end(), [&](const dds::ParticipantGuid& p) { return p != own; }));
  }
  bool WaitForAcks(dds::Duration timeout) const override { return writer_.WaitForAcks(timeout); }

 private:
  const TopicSpec& spec_;
  dds_entity_t participant_;
  dds::Topic<T> topic_;
  dds::Writer<T> writer_;
  Owned<T> owned_;
};

}  // namespace

std::unique_ptr<Tap> MakeTap(const dds::Participant& participant, const TopicSpec& spec,
                             bool best_effort) {
  if (spec.name == tp::kWorldTickTopic)
    return std::make_unique<TypedTap<formation_msgs_WorldTick>>(participant, spec, best_effort);
  if (spec.name == tp::kRobotOutputTopic)
    return std::make_unique<TypedTap<formation_msgs_RobotOutput>>(participant, spec, best_effort);
  if (spec.name == tp::kObstaclesTopic)
    return std::make_unique<TypedTap<formation_msgs_ObstacleSet>>(participant, spec, best_effort);
  if (spec.name == tp::kMissionTopic)
    return std::make_unique<TypedTap<formation_msgs_Mission>>(participant, spec, best_effort);
  if (spec.name == tp::kReadyTopic)
    return std::make_unique<TypedTap<formation_msgs_Ready>>(participant, spec, best_effort);
  throw std::logic_error("not a project topic: " + std::string(spec.name));
}

std::unique_ptr<Publisher> MakePublisher(const dds::Participant& participant, const TopicSpec& spec,
                                         dds::Duration lease) {
  if (spec.name == tp::kWorldTickTopic)
    return std::make_unique<TypedPublisher<formation_msgs_WorldTick>>(participant, spec, lease);
  if (spec.name == tp::kRobotOutputTopic)
    return std::make_unique<TypedPublisher<formation_msgs_RobotOutput>>(participant, spec, lease);
  if (spec.name == tp::kObstaclesTopic)
    return std::make_unique<TypedPublisher<formation_msgs_ObstacleSet>>(participant, spec, lease);
  if (spec.name == tp::kMissionTopic)
    return std::make_unique<TypedPublisher<formation_msgs_Mission>>(participant, spec, lease);
  if (spec.name == tp::kReadyTopic)
    return std::make_unique<TypedPublisher<formation_msgs_Ready>>(participant, spec, lease);
  throw std::logic_error("not a project topic: " + std::string(spec.name));
}

}  // namespace formation::spy
