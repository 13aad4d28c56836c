#include "mcap_writer.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>

#include "common.hpp"
#include "mcap_format.hpp"

namespace formation::spy::mcap {

uint32_t Crc32(uint32_t crc, const void* data, std::size_t n) {
  const auto* p = static_cast<const Bytef*>(data);
  while (n > 0) {  // zlib's length is a uInt
    const uInt step = static_cast<uInt>(std::min<std::size_t>(n, 1u << 30));
    crc = static_cast<uint32_t>(::crc32(crc, p, step));
    p += step;
    n -= step;
  }
  return crc;
}

namespace {

/// Little-endian serialisation into a std::string.
class Out {
 public:
  explicit Out(std::string& s) : s_(s) {}
  Out& u8(uint8_t v) {
    s_.push_back(static_cast<char>(v));
    return *this;
  }
  Out& u16(uint16_t v) { return Le(v, 2); }
  Out& u32(uint32_t v) { return Le(v, 4); }
  Out& u64(uint64_t v) { return Le(v, 8); }
  Out& str(std::string_view v) {
    u32(Size32(v.size()));
    s_.append(v);
    return *this;
  }
  Out& raw(std::string_view v) {
    s_.append(v);
    return *this;
  }
  Out& string_map(const std::map<std::string, std::string>& m) {
    std::string body;
    Out b(body);
    for (const auto& [k, v] : m) b.str(k).str(v);
    return str(body);  // u32 byte length + entries
  }

  static uint32_t Size32(std::size_t n) {
    if (n > std::numeric_limits<uint32_t>::max())
      throw SpyError(kFailure, "MCAP: a field longer than 4 GiB");
    return static_cast<uint32_t>(n);
  }

 private:
  Out& Le(uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) s_.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
    return *this;
  }
  std::string& s_;
};

/// opcode + u64 length + content.
std::string Record(Op op, const std::string& content) {
  std::string r;
  r.reserve(kRecordPrefix + content.size());
  Out(r).u8(op).u64(content.size()).raw(content);
  return r;
}

std::string SchemaRecord(uint16_t id, std::string_view name, std::string_view encoding,
                         std::string_view data) {
  std::string c;
  Out(c).u16(id).str(name).str(encoding).str(data);
  return Record(kSchema, c);
}

std::string ChannelRecord(uint16_t id, uint16_t schema_id, std::string_view topic,
                          std::string_view encoding, const std::map<std::string, std::string>& m) {
  std::string c;
  Out(c).u16(id).u16(schema_id).str(topic).str(encoding).string_map(m);
  return Record(kChannel, c);
}

[[noreturn]] void IoError(const std::string& what, const std::filesystem::path& path) {
  throw SpyError(kFailure, what + " " + path.string() + ": " + std::strerror(errno));
}

}  // namespace

Writer::Writer(const std::filesystem::path& path, std::string_view library, std::size_t chunk_bytes)
    : path_(path), chunk_bytes_(chunk_bytes) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) IoError("cannot create", path);
  std::string header;
  Out(header).str("").str(library);  // profile: none (JSON messages)
  out_.append(kMagic);
  offset_ = kMagic.size();
  data_crc_ = Crc32(0, kMagic.data(), kMagic.size());
  Emit(Record(kHeader, header));
  WriteOut();
}

Writer::~Writer() {
  if (fd_ >= 0) ::close(fd_);
}

void Writer::Emit(const std::string& record) {
  data_crc_ = Crc32(data_crc_, record.data(), record.size());
  out_ += record;
  offset_ += record.size();
}

void Writer::WriteOut() {
  std::size_t done = 0;
  while (done < out_.size()) {
    const ssize_t n = ::write(fd_, out_.data() + done, out_.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      IoError("cannot write", path_);
    }
    done += static_cast<std::size_t>(n);
  }
  out_.clear();
}

uint16_t Writer::AddSchema(std::string_view name, std::string_view encoding,
                           std::string_view data) {
  if (schemas_.size() >= std::numeric_limits<uint16_t>::max())
    throw SpyError(kFailure, "MCAP: too many schemas");
  const uint16_t id = static_cast<uint16_t>(schemas_.size() + 1);
  schemas_.push_back({id, std::string(name), std::string(encoding), std::string(data)});
  chunk_ += SchemaRecord(id, name, encoding, data);
  return id;
}

uint16_t Writer::AddChannel(uint16_t schema_id, std::string_view topic,
                            std::string_view message_encoding,
                            const std::map<std::string, std::string>& metadata) {
  if (schema_id > schemas_.size()) throw SpyError(kFailure, "MCAP: channel of an unknown schema");
  if (channels_.size() >= std::numeric_limits<uint16_t>::max())
    throw SpyError(kFailure, "MCAP: too many channels");
  const uint16_t id = static_cast<uint16_t>(channels_.size());
  channels_.push_back(
      {id, schema_id, std::string(topic), std::string(message_encoding), metadata, 0});
  chunk_ += ChannelRecord(id, schema_id, topic, message_encoding, metadata);
  return id;
}

void Writer::WriteMessage(uint16_t channel, uint32_t sequence, uint64_t log_time_ns,
                          uint64_t publish_time_ns, std::string_view data) {
  if (channel >= channels_.size()) throw SpyError(kFailure, "MCAP: message on an unknown channel");
  chunk_index_[channel].emplace_back(log_time_ns, chunk_.size());
  std::string c;
  c.reserve(22 + data.size());
  Out(c).u16(channel).u32(sequence).u64(log_time_ns).u64(publish_time_ns).raw(data);
  chunk_ += Record(kMessage, c);
  if (!chunk_has_messages_) {
    chunk_start_ns_ = chunk_end_ns_ = log_time_ns;
    chunk_has_messages_ = true;
  }
  chunk_start_ns_ = std::min(chunk_start_ns_, log_time_ns);
  chunk_end_ns_ = std::max(chunk_end_ns_, log_time_ns);
  if (message_count_ == 0) start_ns_ = end_ns_ = log_time_ns;
  start_ns_ = std::min(start_ns_, log_time_ns);
  end_ns_ = std::max(end_ns_, log_time_ns);
  ++message_count_;
  ++channels_[channel].messages;
  if (chunk_.size() >= chunk_bytes_) CloseChunk();
}

void Writer::CloseChunk() {
  if (chunk_.empty()) return;
  const uint64_t start = chunk_has_messages_ ? chunk_start_ns_ : 0;
  const uint64_t end = chunk_has_messages_ ? chunk_end_ns_ : 0;
  std::string c;
  c.reserve(40 + chunk_.size());
  Out(c)
      .u64(start)
      .u64(end)
      .u64(chunk_.size())
      .u32(Crc32(0, chunk_.data(), chunk_.size()))
      .str("")  // uncompressed
      .u64(chunk_.size())
      .raw(chunk_);
  ChunkIndexInfo info{start, end, offset_, 0, {}, 0, chunk_.size()};
  const std::string record = Record(kChunk, c);
  info.length = record.size();
  Emit(record);
  const uint64_t index_start = offset_;
  for (const auto& [channel, entries] : chunk_index_) {
    std::string m;
    Out o(m);
    o.u16(channel).u32(Out::Size32(entries.size() * 16));
    for (const auto& [t, off] : entries) o.u64(t).u64(off);
    info.index_offsets[channel] = offset_;
    Emit(Record(kMessageIndex, m));
  }
  info.index_length = offset_ - index_start;
  chunks_.push_back(std::move(info));
  chunk_.clear();
  chunk_index_.clear();
  chunk_has_messages_ = false;
}

void Writer::AddMetadata(std::string_view name, const std::map<std::string, std::string>& entries) {
  CloseChunk();  // metadata records may not be inside a chunk
  std::string c;
  Out(c).str(name).string_map(entries);
  const std::string record = Record(kMetadata, c);
  metadata_.push_back({offset_, record.size(), std::string(name)});
  Emit(record);
}

void Writer::Flush() {
  if (fd_ < 0) return;
  CloseChunk();
  WriteOut();
}

void Writer::Finish() {
  if (fd_ < 0) return;
  CloseChunk();
  {
    std::string c;
    Out(c).u32(data_crc_);
    const std::string r = Record(kDataEnd, c);
    out_ += r;
    offset_ += r.size();
  }
  // The summary, grouped by opcode; each group gets a SummaryOffset.
  const uint64_t summary_start = offset_;
  std::string summary;
  std::vector<std::tuple<Op, uint64_t, uint64_t>> groups;
  auto group = [&](Op op, auto&& write_all) {
    const std::size_t before = summary.size();
    write_all();
    if (summary.size() > before)
      groups.emplace_back(op, summary_start + before, summary.size() - before);
  };
  group(kSchema, [&] {
    for (const SchemaInfo& s : schemas_) summary += SchemaRecord(s.id, s.name, s.encoding, s.data);
  });
  group(kChannel, [&] {
    for (const ChannelInfo& ch : channels_)
      summary += ChannelRecord(ch.id, ch.schema_id, ch.topic, ch.encoding, ch.metadata);
  });
  group(kChunkIndex, [&] {
    for (const ChunkIndexInfo& ci : chunks_) {
      std::string c;
      Out o(c);
      o.u64(ci.start_ns).u64(ci.end_ns).u64(ci.offset).u64(ci.length);
      std::string m;
      Out mo(m);
      for (const auto& [channel, off] : ci.index_offsets) mo.u16(channel).u64(off);
      o.str(m).u64(ci.index_length).str("").u64(ci.records_size).u64(ci.records_size);
      summary += Record(kChunkIndex, c);
    }
  });
  group(kMetadataIndex, [&] {
    for (const MetadataIndexInfo& mi : metadata_) {
      std::string c;
      Out(c).u64(mi.offset).u64(mi.length).str(mi.name);
      summary += Record(kMetadataIndex, c);
    }
  });
  group(kStatistics, [&] {
    std::string c;
    Out o(c);
    o.u64(message_count_)
        .u16(static_cast<uint16_t>(schemas_.size()))
        .u32(static_cast<uint32_t>(channels_.size()))
        .u32(0)  // attachments
        .u32(static_cast<uint32_t>(metadata_.size()))
        .u32(static_cast<uint32_t>(chunks_.size()))
        .u64(message_count_ ? start_ns_ : 0)
        .u64(message_count_ ? end_ns_ : 0);
    std::string counts;
    Out co(counts);
    for (const ChannelInfo& ch : channels_) co.u16(ch.id).u64(ch.messages);
    o.str(counts);
    summary += Record(kStatistics, c);
  });
  const uint64_t summary_offset_start = summary_start + summary.size();
  for (const auto& [op, start, length] : groups) {
    std::string c;
    Out(c).u8(op).u64(start).u64(length);
    summary += Record(kSummaryOffset, c);
  }
  // Footer: the summary CRC covers the summary, the summary offsets and the
  // footer up to (not including) the CRC field.
  std::string footer;
  Out(footer).u8(kFooter).u64(20).u64(summary_start).u64(summary_offset_start);
  uint32_t crc = Crc32(0, summary.data(), summary.size());
  crc = Crc32(crc, footer.data(), footer.size());
  Out(footer).u32(crc);
  out_ += summary;
  out_ += footer;
  out_.append(kMagic);
  WriteOut();
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) IoError("cannot close", path_);
}

}  // namespace formation::spy::mcap
