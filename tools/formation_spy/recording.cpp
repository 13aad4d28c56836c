#include "recording.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "mcap_reader.hpp"
#include "mcap_recording.hpp"
#include "project_topics.hpp"

namespace formation::spy {
namespace {

constexpr std::size_t kFlushBytes = 256 * 1024;

[[noreturn]] void IoError(const std::string& what, const std::filesystem::path& path) {
  throw SpyError(kFailure, what + " " + path.string() + ": " + std::strerror(errno));
}

}  // namespace

LineFile::LineFile(const std::filesystem::path& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) IoError("cannot create", path);
  buffer_.reserve(kFlushBytes + 4096);
}

LineFile::~LineFile() {
  try {
    Close();
  } catch (...) {
    // Reported by an explicit Close(); a destructor cannot throw.
  }
}

void LineFile::Append(const std::string& line) {
  buffer_ += line;
  buffer_ += '\n';
  ++lines_;
  if (buffer_.size() >= kFlushBytes) Flush();
}

void LineFile::Flush() {
  if (fd_ < 0) return;
  std::size_t done = 0;
  while (done < buffer_.size()) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      IoError("cannot write", path_);
    }
    done += static_cast<std::size_t>(n);
  }
  buffer_.clear();
}

void LineFile::Close() {
  if (fd_ < 0) return;
  Flush();
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) IoError("cannot close", path_);
}

Json ReadRecordingIndex(const std::filesystem::path& dir) {
  const std::filesystem::path p = dir / kRecordingIndex;
  std::ifstream in(p);
  if (!in) {
    throw SpyError(kFailure, dir.string() + " is not a recording: no " + kRecordingIndex +
                                 " (made by formation_spy record)");
  }
  Json j;
  try {
    j = Json::parse(in);
  } catch (const std::exception& e) {
    throw SpyError(kFailure, p.string() + ": not valid JSON: " + e.what());
  }
  if (!j.is_object() || j.value("format", "") != kRecordingFormat) {
    throw SpyError(kFailure, p.string() +
                                 ": not a formation_spy recording index (\"format\" is not \"" +
                                 kRecordingFormat + "\")");
  }
  if (j.value("version", 0) != kRecordingVersion) {
    throw SpyError(kFailure,
                   p.string() + ": recording format version " + j.value("version", Json(0)).dump() +
                       ", this formation_spy reads version " + std::to_string(kRecordingVersion));
  }
  return j;
}

std::vector<RecordedSample> ReadTopicFile(const std::filesystem::path& dir,
                                          const std::string& topic) {
  std::vector<RecordedSample> out;
  const std::filesystem::path p = dir / RecordingFileName(topic);
  std::ifstream in(p);
  if (!in) return out;
  std::string line;
  long long n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    try {
      Json j = Json::parse(line);
      RecordedSample s;
      s.t_s = j.at("t_s").get<double>();
      s.source_timestamp_ns = j.value("source_timestamp_ns", 0LL);
      if (j.contains("sample")) {
        s.data = std::move(j["sample"]);
      } else {
        s.valid = false;
        s.instance_state = j.at("instance_state").get<std::string>();
        s.data = std::move(j.at("key"));
      }
      out.push_back(std::move(s));
    } catch (const std::exception& e) {
      throw SpyError(kFailure, p.string() + ":" + std::to_string(n) + ": " + e.what());
    }
  }
  return out;
}

bool IsMcapFile(const std::filesystem::path& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec) && mcap::HasMagic(path);
}

RecordingReader::RecordingReader(const std::filesystem::path& path) : path_(path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    index_ = ReadRecordingIndex(path);
    return;
  }
  if (!std::filesystem::exists(path, ec))
    throw SpyError(kFailure, path.string() + ": no such recording");
  if (!IsMcapFile(path)) {
    throw SpyError(kFailure, path.string() +
                                 " is not a recording: neither a recording directory nor an MCAP "
                                 "file (it does not start with the MCAP magic bytes)");
  }
  mcap_ = true;
  LoadedRecording rec = ReadMcapRecording(path);
  index_ = std::move(rec.index);
  topics_ = std::move(rec.topics);
  for (const auto& [name, samples] : topics_) loaded_[name] = true;
}

const std::vector<RecordedSample>& RecordingReader::Samples(const std::string& topic) {
  if (!mcap_ && !loaded_[topic]) {
    topics_[topic] = ReadTopicFile(path_, topic);
    loaded_[topic] = true;
  }
  return topics_[topic];
}

}  // namespace formation::spy
