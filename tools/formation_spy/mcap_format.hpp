// The parts of the MCAP container format (mcap.dev/spec, major version 0)
// that formation_spy's writer and reader share: magic bytes, record opcodes
// and the CRC32 the format uses (zlib's, the IEEE polynomial).
//
// Layout of a file as formation_spy writes it:
//   magic, Header, [Chunk (Schema/Channel/Message records), MessageIndex per
//   channel of the chunk] ..., Metadata, DataEnd (CRC of everything before
//   it), summary (Schemas, Channels, ChunkIndexes, MetadataIndexes,
//   Statistics), one SummaryOffset per summary group, Footer, magic.
// All integers are little-endian; strings are u32 length + bytes; maps and
// arrays are u32 byte length + entries.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace formation::spy::mcap {

/// 0x89 "MCAP" '0' "\r\n": the first and the last 8 bytes of a file.
inline constexpr std::string_view kMagic{"\x89MCAP0\r\n", 8};

enum Op : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// Opcode (1 byte) + content length (u64).
inline constexpr std::size_t kRecordPrefix = 9;

/// Continues a CRC32 (start with 0) over `n` more bytes.
uint32_t Crc32(uint32_t crc, const void* data, std::size_t n);

}  // namespace formation::spy::mcap
