// An MCAP reader (mcap_format.hpp) that reads a whole file and checks it:
// magic at both ends, the Header first, every record inside the file, the
// data-section, chunk and summary CRCs (where not 0), chunk sizes, the
// chunk indexes against the chunks, the statistics against the messages
// read, records identical where the spec says so. Anything else is an error
// (SpyError kFailure naming the file and the byte offset), never a crash.
// Reads uncompressed chunks only (formation_spy writes no others).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace formation::spy::mcap {

struct Schema {
  uint16_t id = 0;
  std::string name, encoding, data;
  bool operator==(const Schema&) const = default;
};

struct Channel {
  uint16_t id = 0;
  uint16_t schema_id = 0;  ///< 0: no schema
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
  bool operator==(const Channel&) const = default;
};

struct Message {
  uint16_t channel = 0;
  uint32_t sequence = 0;
  uint64_t log_time_ns = 0;
  uint64_t publish_time_ns = 0;
  std::string data;
};

struct Metadata {
  std::string name;
  std::map<std::string, std::string> entries;
};

struct File {
  std::string profile, library;
  std::map<uint16_t, Schema> schemas;
  std::map<uint16_t, Channel> channels;
  std::vector<Message> messages;  ///< in file order
  std::vector<Metadata> metadata;
  bool has_summary = false;     ///< the footer points to a summary section
  bool has_statistics = false;  ///< ... with a Statistics record (checked)
};

/// True if the file at `path` starts with the MCAP magic bytes.
bool HasMagic(const std::filesystem::path& path);

/// Reads and checks the MCAP file at `path` (see above).
File Read(const std::filesystem::path& path);

/// The same from bytes in memory; `name` is used in error messages.
File Parse(const std::string& bytes, const std::string& name);

}  // namespace formation::spy::mcap
