#include "mcap_recording.hpp"

#include <cmath>
#include <limits>
#include <queue>

#include "mcap_reader.hpp"
#include "mcap_writer.hpp"
#include "schema.hpp"

namespace formation::spy {
namespace {

/// start_ns + t_s, in ns (MCAP timestamps are unsigned).
uint64_t LogTime(long long start_ns, double t_s) {
  if (!std::isfinite(t_s) || std::fabs(t_s) > 1e9)
    throw SpyError(kFailure, "reception time t_s out of range: " + std::to_string(t_s));
  const long long ns = start_ns + std::llround(t_s * 1e9);
  if (ns < 0) throw SpyError(kFailure, "reception time before 1970");
  return static_cast<uint64_t>(ns);
}

/// The sample's sim time in ns, if it has one (world_tick, robot_output).
bool SimTimeNs(const Json& sample, uint64_t& out) {
  auto it = sample.find("time_s");
  if (it == sample.end() || !it->is_number()) return false;
  const double t = it->get<double>();
  if (!std::isfinite(t) || t < 0 || t > 1.8e10) return false;
  out = static_cast<uint64_t>(std::llround(t * 1e9));
  return true;
}

Json StateSchema() {
  return Json{{"$schema", "https://json-schema.org/draft/2020-12/schema"},
              {"title", "formation_spy::InstanceState"},
              {"description",
               "A DDS instance state change seen by the recorder: a writer of the topic left "
               "(no_writers) or disposed the instance"},
              {"type", "object"},
              {"properties",
               {{"topic", {{"type", "string"}}},
                {"instance_state", {{"enum", {"disposed", "no_writers"}}}},
                {"key", {{"type", "object"}}},
                {"source_timestamp_ns", {{"type", "integer"}}}}},
              {"required", {"topic", "instance_state", "key", "source_timestamp_ns"}}};
}

}  // namespace

McapRecordingWriter::McapRecordingWriter(const std::filesystem::path& path,
                                         const std::vector<const TopicSpec*>& topics,
                                         long long start_ns)
    : writer_(std::make_unique<mcap::Writer>(path, "formation_spy")), start_ns_(start_ns) {
  for (const TopicSpec* t : topics) {
    const std::string name(t->name);
    const uint16_t schema =
        writer_->AddSchema(t->type_name, "jsonschema", TopicJsonSchema(name).dump());
    channels_[name].id = writer_->AddChannel(schema, name, "json");
  }
}

McapRecordingWriter::~McapRecordingWriter() = default;

void McapRecordingWriter::AddSceneChannels(const SceneChannelParams& params) {
  scene_ = std::make_unique<McapScene>(*writer_, params);
}

void McapRecordingWriter::Add(const std::string& topic, const RecordedSample& s) {
  const uint64_t log_ns = LogTime(start_ns_, s.t_s);
  if (scene_) scene_->Add(topic, s, log_ns);
  if (s.valid) {
    auto it = channels_.find(topic);
    if (it == channels_.end())
      throw SpyError(kFailure, "MCAP recording: no channel for topic " + topic);
    uint64_t publish_ns = log_ns;
    SimTimeNs(s.data, publish_ns);
    writer_->WriteMessage(it->second.id, it->second.sequence++, log_ns, publish_ns, s.data.dump());
    return;
  }
  if (!has_state_channel_) {
    const uint16_t schema =
        writer_->AddSchema("formation_spy::InstanceState", "jsonschema", StateSchema().dump());
    state_.id = writer_->AddChannel(schema, kMcapStateTopic, "json");
    has_state_channel_ = true;
  }
  const Json m{{"topic", topic},
               {"instance_state", s.instance_state},
               {"key", s.data},
               {"source_timestamp_ns", s.source_timestamp_ns}};
  writer_->WriteMessage(state_.id, state_.sequence++, log_ns, log_ns, m.dump());
}

void McapRecordingWriter::Flush() {
  writer_->Flush();
}

void McapRecordingWriter::Finish(const Json& index) {
  std::map<std::string, std::string> entries;
  for (auto it = index.begin(); it != index.end(); ++it) entries[it.key()] = it.value().dump();
  writer_->AddMetadata(kMcapIndexMetadata, entries);
  writer_->Finish();
}

LoadedRecording ReadMcapRecording(const std::filesystem::path& path) {
  const mcap::File file = mcap::Read(path);
  LoadedRecording rec;
  for (const mcap::Metadata& m : file.metadata) {
    if (m.name != kMcapIndexMetadata) continue;
    rec.index = Json::object();
    for (const auto& [k, v] : m.entries) {
      try {
        rec.index[k] = Json::parse(v);
      } catch (const std::exception&) {
        rec.index[k] = v;
      }
    }
  }
  const bool ours = rec.index.is_object() && rec.index.value("format", "") == kRecordingFormat;
  long long start_ns = 0;
  if (ours && rec.index.contains("start_time_ns") && rec.index["start_time_ns"].is_number_integer())
    start_ns = rec.index["start_time_ns"].get<long long>();
  else if (!file.messages.empty())
    start_ns = static_cast<long long>(file.messages.front().log_time_ns);
  if (!ours) {
    rec.index = Json{{"format", kRecordingFormat},
                     {"version", kRecordingVersion},
                     {"start_time_ns", start_ns},
                     {"complete", true},
                     {"note", "MCAP file without formation_spy's recording metadata"}};
  }

  // Which channels are read: the project topics and the state changes.
  enum class Kind { kSkip, kTopic, kState };
  std::map<uint16_t, Kind> kinds;
  for (const auto& [id, ch] : file.channels) {
    Kind k = Kind::kSkip;
    if (FindProjectTopic(ch.topic) != nullptr) k = Kind::kTopic;
    if (ch.topic == kMcapStateTopic) k = Kind::kState;
    if (k != Kind::kSkip && ch.message_encoding != "json")
      throw SpyError(kFailure, path.string() + ": channel " + std::to_string(id) + " (" + ch.topic +
                                   ") has message encoding '" + ch.message_encoding +
                                   "'; formation_spy reads \"json\"");
    if (k == Kind::kTopic) rec.topics[ch.topic];  // present, maybe empty
    kinds[id] = k;
  }
  std::size_t n = 0;
  for (const mcap::Message& m : file.messages) {
    ++n;
    const Kind kind = kinds.at(m.channel);
    if (kind == Kind::kSkip) continue;
    const mcap::Channel& ch = file.channels.at(m.channel);
    Json j;
    try {
      j = Json::parse(m.data);
    } catch (const std::exception& e) {
      throw SpyError(kFailure, path.string() + ": message " + std::to_string(n) + " on " +
                                   ch.topic + " is not valid JSON: " + e.what());
    }
    if (!j.is_object())
      throw SpyError(kFailure, path.string() + ": message " + std::to_string(n) + " on " +
                                   ch.topic + " is not a JSON object");
    RecordedSample s;
    s.t_s = (static_cast<double>(static_cast<long long>(m.log_time_ns) - start_ns)) * 1e-9;
    if (kind == Kind::kTopic) {
      s.data = std::move(j);
      rec.topics[ch.topic].push_back(std::move(s));
      continue;
    }
    try {
      const std::string topic = j.at("topic").get<std::string>();
      s.valid = false;
      s.instance_state = j.at("instance_state").get<std::string>();
      s.source_timestamp_ns = j.at("source_timestamp_ns").get<long long>();
      s.data = j.at("key");
      if (FindProjectTopic(topic) != nullptr) rec.topics[topic].push_back(std::move(s));
    } catch (const std::exception& e) {
      throw SpyError(kFailure, path.string() + ": message " + std::to_string(n) + " on " +
                                   ch.topic + ": " + e.what());
    }
  }
  return rec;
}

void WriteMcapRecording(const LoadedRecording& rec, const std::filesystem::path& path,
                        const SceneChannelParams* scene) {
  std::vector<const TopicSpec*> specs;
  for (const TopicSpec& t : ProjectTopics()) {
    if (rec.topics.count(std::string(t.name))) specs.push_back(&t);
  }
  long long start_ns = 0;
  if (rec.index.contains("start_time_ns") && rec.index["start_time_ns"].is_number_integer())
    start_ns = rec.index["start_time_ns"].get<long long>();
  McapRecordingWriter w(path, specs, start_ns);
  if (scene) w.AddSceneChannels(*scene);
  // Merge the topics by reception time; a topic's own order is kept (ties:
  // the earlier topic in ProjectTopics order first).
  struct Head {
    double t_s;
    std::size_t topic, i;
  };
  auto later = [](const Head& a, const Head& b) {
    return a.t_s != b.t_s ? a.t_s > b.t_s : a.topic > b.topic;
  };
  std::priority_queue<Head, std::vector<Head>, decltype(later)> heads(later);
  std::vector<const std::vector<RecordedSample>*> lists;
  std::vector<std::string> names;
  for (const TopicSpec* t : specs) {
    names.emplace_back(t->name);
    lists.push_back(&rec.topics.at(names.back()));
    if (!lists.back()->empty()) heads.push({lists.back()->front().t_s, lists.size() - 1, 0});
  }
  while (!heads.empty()) {
    const Head h = heads.top();
    heads.pop();
    w.Add(names[h.topic], (*lists[h.topic])[h.i]);
    if (h.i + 1 < lists[h.topic]->size())
      heads.push({(*lists[h.topic])[h.i + 1].t_s, h.topic, h.i + 1});
  }
  w.Finish(rec.index);
}

}  // namespace formation::spy
