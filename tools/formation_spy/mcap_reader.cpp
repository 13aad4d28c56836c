#include "mcap_reader.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>

#include "common.hpp"
#include "mcap_format.hpp"

namespace formation::spy::mcap {
namespace {

std::string Hex(unsigned v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02X", v);
  return buf;
}

const char* OpName(uint8_t op) {
  switch (op) {
    case kHeader:
      return "Header";
    case kFooter:
      return "Footer";
    case kSchema:
      return "Schema";
    case kChannel:
      return "Channel";
    case kMessage:
      return "Message";
    case kChunk:
      return "Chunk";
    case kMessageIndex:
      return "MessageIndex";
    case kChunkIndex:
      return "ChunkIndex";
    case kAttachment:
      return "Attachment";
    case kAttachmentIndex:
      return "AttachmentIndex";
    case kStatistics:
      return "Statistics";
    case kMetadata:
      return "Metadata";
    case kMetadataIndex:
      return "MetadataIndex";
    case kSummaryOffset:
      return "SummaryOffset";
    case kDataEnd:
      return "DataEnd";
    default:
      return "unknown";
  }
}

/// Bounds-checked little-endian reading of one record's content; `base` is
/// the file offset of the content, for messages.
class In {
 public:
  In(const std::string& name, const char* p, uint64_t n, uint64_t base)
      : name_(name), p_(p), n_(n), base_(base) {}

  uint8_t u8() { return static_cast<uint8_t>(Le(1)); }
  uint16_t u16() { return static_cast<uint16_t>(Le(2)); }
  uint32_t u32() { return static_cast<uint32_t>(Le(4)); }
  uint64_t u64() { return Le(8); }
  std::string str() { return std::string(bytes(u32())); }
  std::string_view bytes(uint64_t n) {
    Need(n);
    std::string_view v(p_ + pos_, n);
    pos_ += n;
    return v;
  }
  std::string_view rest() { return bytes(n_ - pos_); }
  std::map<std::string, std::string> string_map() {
    const uint32_t len = u32();
    In m(name_, p_ + pos_, len, base_ + pos_);
    Need(len);
    pos_ += len;
    std::map<std::string, std::string> out;
    while (!m.done()) {
      std::string k = m.str();
      out[std::move(k)] = m.str();
    }
    return out;
  }
  bool done() const { return pos_ == n_; }
  uint64_t offset() const { return base_ + pos_; }

  [[noreturn]] void Fail(const std::string& what) const {
    throw SpyError(kFailure,
                   name_ + ": corrupt MCAP at byte " + std::to_string(offset()) + ": " + what);
  }

 private:
  void Need(uint64_t n) const {
    if (n > n_ - pos_)
      Fail("a field runs past the end of its record (" + std::to_string(n) + " bytes wanted, " +
           std::to_string(n_ - pos_) + " left)");
  }
  uint64_t Le(int bytes) {
    Need(static_cast<uint64_t>(bytes));
    uint64_t v = 0;
    for (int i = 0; i < bytes; ++i)
      v |= static_cast<uint64_t>(static_cast<unsigned char>(p_[pos_ + i])) << (8 * i);
    pos_ += static_cast<uint64_t>(bytes);
    return v;
  }

  const std::string& name_;
  const char* p_;
  uint64_t n_;
  uint64_t base_;
  uint64_t pos_ = 0;
};

struct RecordView {
  uint8_t op;
  uint64_t start;          ///< file offset of the opcode
  uint64_t content_start;  ///< file offset of the content
  uint64_t length;         ///< content length
  uint64_t end() const { return content_start + length; }
};

class Parser {
 public:
  Parser(const std::string& bytes, const std::string& name) : b_(bytes), name_(name) {}

  File Run() {
    if (b_.size() < kMagic.size() || std::memcmp(b_.data(), kMagic.data(), kMagic.size()) != 0)
      throw SpyError(kFailure,
                     name_ + ": not an MCAP file (it does not start with the MCAP magic)");
    uint64_t pos = kMagic.size();
    RecordView r = Next(pos, "the Header");
    if (r.op != kHeader)
      Fail(r.start, std::string("the first record is a ") + OpName(r.op) + ", not the Header");
    {
      In in = Content(r);
      file_.profile = in.str();
      file_.library = in.str();
    }
    pos = r.end();
    // Data section.
    for (;;) {
      r = Next(pos, "the data section");
      pos = r.end();
      if (r.op == kDataEnd || r.op == kFooter) break;
      DataRecord(r);
    }
    uint64_t footer_start = r.start;
    if (r.op == kDataEnd) {
      In in = Content(r);
      const uint32_t crc = in.u32();
      if (crc != 0 && crc != Crc32(0, b_.data(), r.start))
        Fail(r.start, "the data section's CRC does not match its bytes (the file was altered)");
      summary_start_ = pos;
      for (;;) {
        r = Next(pos, "the summary section");
        pos = r.end();
        if (r.op == kFooter) break;
        SummaryRecord(r);
      }
      footer_start = r.start;
    }
    Footer(r, footer_start);
    if (pos + kMagic.size() > b_.size())
      Fail(pos, "truncated: the file ends before the closing magic bytes");
    if (std::memcmp(b_.data() + pos, kMagic.data(), kMagic.size()) != 0)
      Fail(pos, "the closing magic bytes are wrong");
    if (pos + kMagic.size() != b_.size())
      Fail(pos + kMagic.size(),
           std::to_string(b_.size() - pos - kMagic.size()) + " bytes after the closing magic");
    CheckIndexes();
    return std::move(file_);
  }

 private:
  [[noreturn]] void Fail(uint64_t at, const std::string& what) const {
    throw SpyError(kFailure, name_ + ": corrupt MCAP at byte " + std::to_string(at) + ": " + what);
  }

  /// The record at `pos`: of the file, or of a chunk's records ending at `limit`.
  RecordView Next(uint64_t pos, const char* where, uint64_t limit = UINT64_MAX) const {
    const uint64_t end = limit == UINT64_MAX ? b_.size() : limit;
    if (pos + kRecordPrefix > end) {
      if (limit != UINT64_MAX) Fail(pos, "a record runs past the end of its chunk");
      throw SpyError(kFailure, name_ + ": truncated MCAP: the file ends at byte " +
                                   std::to_string(b_.size()) + " inside " + where +
                                   " (no footer: the recording was cut short or the file is "
                                   "incomplete)");
    }
    RecordView r;
    r.op = static_cast<uint8_t>(b_[pos]);
    r.start = pos;
    r.content_start = pos + kRecordPrefix;
    uint64_t len = 0;
    for (int i = 0; i < 8; ++i)
      len |= static_cast<uint64_t>(static_cast<unsigned char>(b_[pos + 1 + i])) << (8 * i);
    r.length = len;
    if (len > end - r.content_start) {
      if (limit != UINT64_MAX)
        Fail(pos, std::string("a ") + OpName(r.op) + " record runs past the end of its chunk");
      throw SpyError(kFailure, name_ + ": truncated MCAP: a " + OpName(r.op) + " record (" +
                                   Hex(r.op) + ") at byte " + std::to_string(pos) + " claims " +
                                   std::to_string(len) + " bytes, the file has " +
                                   std::to_string(end - r.content_start) + " left (" + where +
                                   "; the recording was cut short or the file is damaged)");
    }
    return r;
  }

  In Content(const RecordView& r) const {
    return In(name_, b_.data() + r.content_start, r.length, r.content_start);
  }

  void DataRecord(const RecordView& r) {
    switch (r.op) {
      case kSchema:
      case kChannel:
      case kMessage:
        ChunkableRecord(r);
        return;
      case kChunk:
        Chunk(r);
        return;
      case kMessageIndex:
      case kAttachment:
        return;  // indexes are rebuilt from the chunks; attachments unused
      case kMetadata: {
        In in = Content(r);
        Metadata m;
        m.name = in.str();
        m.entries = in.string_map();
        metadata_offsets_.insert(r.start);
        file_.metadata.push_back(std::move(m));
        return;
      }
      case kHeader:
      case kChunkIndex:
      case kAttachmentIndex:
      case kStatistics:
      case kMetadataIndex:
      case kSummaryOffset:
        Fail(r.start, std::string("a ") + OpName(r.op) + " record inside the data section");
      default:
        return;  // an opcode of a later format version or an extension: skipped
    }
  }

  void ChunkableRecord(const RecordView& r) {
    In in = Content(r);
    if (r.op == kSchema) {
      Schema s;
      s.id = in.u16();
      s.name = in.str();
      s.encoding = in.str();
      s.data = in.str();
      if (s.id == 0) return;  // "invalid, ignored by readers"
      AddSchema(s, r.start);
    } else if (r.op == kChannel) {
      Channel c;
      c.id = in.u16();
      c.schema_id = in.u16();
      c.topic = in.str();
      c.message_encoding = in.str();
      c.metadata = in.string_map();
      if (c.schema_id != 0 && !file_.schemas.count(c.schema_id))
        Fail(r.start, "channel " + std::to_string(c.id) + " (" + c.topic + ") refers to schema " +
                          std::to_string(c.schema_id) + ", which comes nowhere before it");
      AddChannel(c, r.start);
    } else {
      Message m;
      m.channel = in.u16();
      m.sequence = in.u32();
      m.log_time_ns = in.u64();
      m.publish_time_ns = in.u64();
      m.data = std::string(in.rest());
      if (!file_.channels.count(m.channel))
        Fail(r.start, "a message on channel " + std::to_string(m.channel) +
                          ", which no Channel record before it defines");
      ++counted_[m.channel];
      file_.messages.push_back(std::move(m));
    }
  }

  void AddSchema(const Schema& s, uint64_t at) {
    auto [it, inserted] = file_.schemas.emplace(s.id, s);
    if (!inserted && !(it->second == s))
      Fail(at, "two different Schema records with id " + std::to_string(s.id));
  }
  void AddChannel(const Channel& c, uint64_t at) {
    auto [it, inserted] = file_.channels.emplace(c.id, c);
    if (!inserted && !(it->second == c))
      Fail(at, "two different Channel records with id " + std::to_string(c.id));
  }

  void Chunk(const RecordView& r) {
    In in = Content(r);
    in.u64();  // message_start_time
    in.u64();  // message_end_time
    const uint64_t uncompressed_size = in.u64();
    const uint32_t crc = in.u32();
    const std::string compression = in.str();
    const uint64_t size = in.u64();
    const uint64_t records_start = in.offset();
    in.bytes(size);
    if (!compression.empty())
      Fail(r.start, "a chunk compressed with '" + compression +
                        "': formation_spy reads uncompressed chunks only");
    if (size != uncompressed_size)
      Fail(r.start, "an uncompressed chunk whose size (" + std::to_string(size) +
                        ") differs from its uncompressed_size (" +
                        std::to_string(uncompressed_size) + ")");
    if (crc != 0 && crc != Crc32(0, b_.data() + records_start, size))
      Fail(r.start, "the chunk's CRC does not match its records (the file was altered)");
    chunks_[r.start] = r.end() - r.start;
    uint64_t pos = records_start;
    const uint64_t end = records_start + size;
    while (pos < end) {
      const RecordView inner = Next(pos, "a chunk", end);
      pos = inner.end();
      if (inner.op == kSchema || inner.op == kChannel || inner.op == kMessage) {
        ChunkableRecord(inner);
      } else if (inner.op < 0x80) {
        Fail(inner.start, std::string("a ") + OpName(inner.op) + " record inside a chunk");
      }
    }
  }

  void SummaryRecord(const RecordView& r) {
    In in = Content(r);
    switch (r.op) {
      case kSchema: {
        Schema s;
        s.id = in.u16();
        s.name = in.str();
        s.encoding = in.str();
        s.data = in.str();
        if (s.id != 0) AddSchema(s, r.start);
        return;
      }
      case kChannel: {
        Channel c;
        c.id = in.u16();
        c.schema_id = in.u16();
        c.topic = in.str();
        c.message_encoding = in.str();
        c.metadata = in.string_map();
        if (c.schema_id != 0 && !file_.schemas.count(c.schema_id))
          Fail(r.start, "channel " + std::to_string(c.id) + " refers to an unknown schema");
        AddChannel(c, r.start);
        return;
      }
      case kChunkIndex: {
        in.u64();
        in.u64();
        const uint64_t offset = in.u64();
        const uint64_t length = in.u64();
        chunk_indexes_.emplace_back(r.start, offset, length);
        return;
      }
      case kMetadataIndex: {
        metadata_indexes_.emplace_back(r.start, in.u64());
        return;
      }
      case kStatistics: {
        if (file_.has_statistics) Fail(r.start, "a second Statistics record");
        file_.has_statistics = true;
        stats_at_ = r.start;
        stats_messages_ = in.u64();
        in.u16();  // schema_count
        in.u32();  // channel_count
        in.u32();  // attachment_count
        stats_metadata_ = in.u32();
        stats_chunks_ = in.u32();
        in.u64();
        in.u64();
        const uint32_t len = in.u32();
        const std::string_view body = in.bytes(len);
        In c(name_, body.data(), body.size(), r.content_start);
        while (!c.done()) {
          const uint16_t id = c.u16();
          stats_counts_[id] = c.u64();
        }
        return;
      }
      case kAttachmentIndex:
      case kSummaryOffset:
        return;
      case kHeader:
      case kMessage:
      case kChunk:
      case kMessageIndex:
      case kAttachment:
      case kMetadata:
      case kDataEnd:
        Fail(r.start, std::string("a ") + OpName(r.op) + " record in the summary section");
      default:
        return;
    }
  }

  void Footer(const RecordView& r, uint64_t footer_start) {
    In in = Content(r);
    const uint64_t summary_start = in.u64();
    const uint64_t summary_offset_start = in.u64();
    const uint32_t crc = in.u32();
    (void)summary_offset_start;
    if (summary_start != 0) {
      if (summary_start != summary_start_ || summary_start_ == 0)
        Fail(r.start, "the footer's summary_start (" + std::to_string(summary_start) +
                          ") is not where the summary begins (" + std::to_string(summary_start_) +
                          ")");
      file_.has_summary = true;
      // Summary, summary offsets, and the footer up to its CRC field.
      const uint64_t covered = footer_start + kRecordPrefix + 16 - summary_start;
      if (crc != 0 && crc != Crc32(0, b_.data() + summary_start, covered))
        Fail(r.start, "the summary's CRC does not match its bytes (the file was altered)");
    }
  }

  void CheckIndexes() const {
    for (const auto& [at, offset, length] : chunk_indexes_) {
      auto it = chunks_.find(offset);
      if (it == chunks_.end() || it->second != length)
        Fail(at, "a chunk index points to byte " + std::to_string(offset) +
                     ", where there is no chunk of " + std::to_string(length) + " bytes");
    }
    for (const auto& [at, offset] : metadata_indexes_) {
      if (!metadata_offsets_.count(offset))
        Fail(at, "a metadata index points to byte " + std::to_string(offset) +
                     ", where there is no Metadata record");
    }
    if (!file_.has_statistics) return;
    if (stats_messages_ != file_.messages.size())
      Fail(stats_at_, "the statistics count " + std::to_string(stats_messages_) +
                          " messages, the file holds " + std::to_string(file_.messages.size()));
    if (stats_chunks_ != chunks_.size() || stats_metadata_ != file_.metadata.size())
      Fail(stats_at_, "the statistics' chunk or metadata count differs from the file's");
    for (const auto& [id, n] : stats_counts_) {
      auto it = counted_.find(id);
      const uint64_t got = it == counted_.end() ? 0 : it->second;
      if (got != n)
        Fail(stats_at_, "the statistics count " + std::to_string(n) + " messages on channel " +
                            std::to_string(id) + ", the file holds " + std::to_string(got));
    }
  }

  const std::string& b_;
  const std::string& name_;
  File file_;
  uint64_t summary_start_ = 0;
  std::map<uint64_t, uint64_t> chunks_;  ///< offset -> record length
  std::set<uint64_t> metadata_offsets_;
  std::vector<std::tuple<uint64_t, uint64_t, uint64_t>> chunk_indexes_;
  std::vector<std::pair<uint64_t, uint64_t>> metadata_indexes_;
  std::map<uint16_t, uint64_t> counted_;
  uint64_t stats_at_ = 0, stats_messages_ = 0;
  uint32_t stats_metadata_ = 0, stats_chunks_ = 0;
  std::map<uint16_t, uint64_t> stats_counts_;
};

}  // namespace

bool HasMagic(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char buf[8] = {};
  if (!in.read(buf, sizeof buf)) return false;
  return std::string_view(buf, sizeof buf) == kMagic;
}

File Read(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw SpyError(kFailure, "cannot open " + path.string() + ": " + std::strerror(errno));
  const std::streamoff size = in.tellg();
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  if (!in.read(bytes.data(), size)) throw SpyError(kFailure, "cannot read " + path.string());
  return Parse(bytes, path.string());
}

File Parse(const std::string& bytes, const std::string& name) {
  return Parser(bytes, name).Run();
}

}  // namespace formation::spy::mcap
