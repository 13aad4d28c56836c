// An MCAP writer (mcap_format.hpp): messages go into uncompressed chunks
// with a message index per channel; Finish() writes the data-end record and
// the summary (schemas, channels, chunk indexes, metadata indexes,
// statistics, summary offsets) and the footer, so indexed readers can seek.
// Bytes reach the file only as whole chunks / records (write(2) of the
// buffer), at Flush() or when a chunk is full; a process killed before
// Finish() leaves a file without footer, which readers report as truncated.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace formation::spy::mcap {

class Writer {
 public:
  /// Creates / truncates `path` and writes magic + Header. Throws SpyError
  /// (kFailure) on I/O errors.
  Writer(const std::filesystem::path& path, std::string_view library,
         std::size_t chunk_bytes = 1 << 20);
  ~Writer();  ///< closes the file (without summary if Finish was not called)
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// A schema (id 1, 2, ...), written into the current chunk.
  uint16_t AddSchema(std::string_view name, std::string_view encoding, std::string_view data);
  /// A channel (id 0, 1, ...) of schema `schema_id` (0: none).
  uint16_t AddChannel(uint16_t schema_id, std::string_view topic, std::string_view message_encoding,
                      const std::map<std::string, std::string>& metadata = {});
  /// One message; times in ns. `channel` must come from AddChannel.
  void WriteMessage(uint16_t channel, uint32_t sequence, uint64_t log_time_ns,
                    uint64_t publish_time_ns, std::string_view data);
  /// A metadata record in the data section (after the open chunk).
  void AddMetadata(std::string_view name, const std::map<std::string, std::string>& entries);

  /// Closes the open chunk (if it holds anything) and writes all buffered
  /// bytes to the file.
  void Flush();
  /// Flush, data end, summary, footer, magic; closes the file.
  void Finish();

  uint64_t message_count() const { return message_count_; }

 private:
  struct SchemaInfo {
    uint16_t id;
    std::string name, encoding, data;
  };
  struct ChannelInfo {
    uint16_t id, schema_id;
    std::string topic, encoding;
    std::map<std::string, std::string> metadata;
    uint64_t messages = 0;
  };
  struct ChunkIndexInfo {
    uint64_t start_ns, end_ns, offset, length;
    std::map<uint16_t, uint64_t> index_offsets;
    uint64_t index_length, records_size;
  };
  struct MetadataIndexInfo {
    uint64_t offset, length;
    std::string name;
  };

  void CloseChunk();
  void Emit(const std::string& record);  ///< appends to the file buffer, updating the data CRC
  void WriteOut();                       ///< the file buffer to the file

  std::filesystem::path path_;
  int fd_ = -1;
  std::size_t chunk_bytes_;
  std::string out_;        ///< bytes not yet written to the file
  uint64_t offset_ = 0;    ///< file offset of the end of out_
  uint32_t data_crc_ = 0;  ///< over the data section so far
  std::string chunk_;      ///< records of the open chunk
  uint64_t chunk_start_ns_ = 0, chunk_end_ns_ = 0;
  bool chunk_has_messages_ = false;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>>
      chunk_index_;  ///< channel -> (time, offset)
  std::vector<SchemaInfo> schemas_;
  std::vector<ChannelInfo> channels_;
  std::vector<ChunkIndexInfo> chunks_;
  std::vector<MetadataIndexInfo> metadata_;
  uint64_t message_count_ = 0, start_ns_ = 0, end_ns_ = 0;
};

}  // namespace formation::spy::mcap
