// The recording format (docs/inspection.md, "Recording format"):
//   DIR/recording.json            what was recorded (written at the start with
//                                 "complete": false, rewritten at the end)
//   DIR/<topic, '/' -> '_'>.jsonl one line per sample:
//     {"t_s": reception time since the start [s], "source_timestamp_ns": ...,
//      "sample": {IDL fields}}
//   or, for an instance state change (a writer left or disposed):
//     {"t_s": ..., "source_timestamp_ns": ..., "instance_state": "disposed" |
//      "no_writers", "key": {key fields}}
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "common.hpp"

namespace formation::spy {

inline constexpr const char* kRecordingFormat = "formation_spy recording";
inline constexpr int kRecordingVersion = 1;
inline constexpr const char* kRecordingIndex = "recording.json";

/// An append-only file of complete lines. Lines are buffered and written
/// with write(2) in whole lines only, so the file never ends in a partial
/// line even if the process is killed between flushes (it may then lack the
/// lines since the last flush).
class LineFile {
 public:
  explicit LineFile(const std::filesystem::path& path);  ///< creates / truncates
  ~LineFile();
  LineFile(const LineFile&) = delete;
  LineFile& operator=(const LineFile&) = delete;

  void Append(const std::string& line);  ///< adds '\n'; flushes past 256 KiB
  void Flush();                          ///< throws SpyError(kFailure) on I/O error
  void Close();
  long long lines() const { return lines_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::string buffer_;
  long long lines_ = 0;
};

/// One line of a recording file, decoded.
struct RecordedSample {
  double t_s = 0;
  long long source_timestamp_ns = 0;
  bool valid = true;           ///< false: a state change
  std::string instance_state;  ///< state changes: "disposed" / "no_writers"
  Json data;                   ///< "sample" (valid) or "key" (state change)
};

/// Reads DIR/recording.json and checks format and version (SpyError kFailure
/// with a clear message otherwise).
Json ReadRecordingIndex(const std::filesystem::path& dir);

/// Reads the lines of one topic file of a recording; a missing file gives
/// an empty list; a malformed line throws SpyError(kFailure) "FILE:LINE: ...".
std::vector<RecordedSample> ReadTopicFile(const std::filesystem::path& dir,
                                          const std::string& topic);

/// True if `path` is a file that starts with the MCAP magic bytes.
bool IsMcapFile(const std::filesystem::path& path);

/// A recording opened for reading, whatever its container: a directory
/// written by `record` (JSON lines) or an MCAP file (`record --format mcap`,
/// `convert`; mcap_recording.hpp), told apart by the MCAP magic bytes, not by
/// the name. An MCAP file is read and checked whole when opened (a truncated
/// or corrupt file throws SpyError kFailure before anything is returned); a
/// directory's index is read when opened, a topic file when first asked for.
class RecordingReader {
 public:
  explicit RecordingReader(const std::filesystem::path& path);

  bool is_mcap() const { return mcap_; }
  /// recording.json, or the MCAP file's index metadata.
  const Json& index() const { return index_; }
  /// The records of one topic in recording order (empty if not recorded).
  const std::vector<RecordedSample>& Samples(const std::string& topic);

 private:
  std::filesystem::path path_;
  bool mcap_ = false;
  Json index_;
  std::map<std::string, std::vector<RecordedSample>> topics_;
  std::map<std::string, bool> loaded_;
};

}  // namespace formation::spy
