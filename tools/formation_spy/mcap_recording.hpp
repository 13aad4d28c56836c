// Recordings as MCAP files (docs/inspection.md, "MCAP recordings"): how a
// formation_spy recording maps onto MCAP.
//   - one channel per recorded project topic: topic = the DDS topic name,
//     message encoding "json", the message = the sample exactly as codec.hpp's
//     ToJson writes it (what `echo` prints, without source_timestamp_ns);
//     schema = the topic's JSON Schema (schema.hpp, encoding "jsonschema",
//     named after the DDS type);
//   - log time = reception time (ns since the epoch), publish time = the
//     sample's sim time (time_s, for world_tick and robot_output), else the
//     log time; sequence = the sample's number on its channel;
//   - instance state changes (a writer left or disposed) on one extra
//     channel, "formation_spy/instance_state" (only if there are any):
//     {"topic", "instance_state", "key", "source_timestamp_ns"};
//   - the recording index (recording.json of a JSON-lines recording) in a
//     Metadata record named "formation_spy recording", one entry per index
//     key, each value as JSON text.
// The DDS source timestamps of the samples are not kept.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common.hpp"
#include "mcap_scene.hpp"
#include "project_topics.hpp"
#include "recording.hpp"

namespace formation::spy {

namespace mcap {
class Writer;
}

inline constexpr const char* kMcapStateTopic = "formation_spy/instance_state";
inline constexpr const char* kMcapIndexMetadata = "formation_spy recording";

/// Writes a recording into an MCAP file, sample by sample.
class McapRecordingWriter {
 public:
  /// Creates `path` with one channel per topic of `topics`; times are
  /// start_ns + t_s. Throws SpyError on I/O errors.
  McapRecordingWriter(const std::filesystem::path& path,
                      const std::vector<const TopicSpec*>& topics, long long start_ns);
  ~McapRecordingWriter();
  McapRecordingWriter(const McapRecordingWriter&) = delete;
  McapRecordingWriter& operator=(const McapRecordingWriter&) = delete;

  /// Adds the scene channels (mcap_scene.hpp), derived from the samples
  /// added from now on.
  void AddSceneChannels(const SceneChannelParams& params);
  /// One sample (valid) or state change of `topic`, received at t_s.
  void Add(const std::string& topic, const RecordedSample& s);
  /// Writes what is buffered (closes the open chunk).
  void Flush();
  /// The index as metadata, then summary and footer; closes the file.
  void Finish(const Json& index);

 private:
  struct Channel {
    uint16_t id;
    uint32_t sequence = 0;
  };
  std::unique_ptr<mcap::Writer> writer_;
  long long start_ns_;
  std::map<std::string, Channel> channels_;
  bool has_state_channel_ = false;
  Channel state_{0};
  std::unique_ptr<McapScene> scene_;  ///< the scene channels, if added
};

/// A whole recording in memory: its index and every topic's records in
/// recording order.
struct LoadedRecording {
  Json index;
  std::map<std::string, std::vector<RecordedSample>> topics;
};

/// Reads an MCAP recording (mcap_reader.hpp checks the file). Channels of
/// other topics than the project's are skipped; a project-topic channel
/// whose encoding is not "json", or a message that is not a JSON object,
/// is an error (SpyError kFailure). An MCAP file without formation_spy's
/// index metadata gets a minimal index (start time = first log time).
LoadedRecording ReadMcapRecording(const std::filesystem::path& path);

/// Writes `rec` as an MCAP file (convert), messages in reception order.
/// With `scene`: the scene channels too (mcap_scene.hpp).
void WriteMcapRecording(const LoadedRecording& rec, const std::filesystem::path& path,
                        const SceneChannelParams* scene = nullptr);

}  // namespace formation::spy
