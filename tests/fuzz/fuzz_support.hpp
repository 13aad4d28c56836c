// Shared pieces of the fuzz targets (tests/fuzz/README.md).
//
// Every target is a libFuzzer entry point (LLVMFuzzerTestOneInput). The same
// source is compiled twice: with clang -fsanitize=fuzzer,address,undefined
// into a fuzzer (tests/fuzz/run_fuzzers.sh), and with the main build's g++
// into a regression runner (regress_main.cpp) that feeds it every file of its
// corpus.
#pragma once

#include <dds/dds.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "formation/scenario.hpp"

struct ddsi_sertype;

namespace formation::fuzz {

/// A violated invariant: prints what and aborts, which libFuzzer (and the
/// regression runner, through the abort) records as a crash of this input.
[[noreturn]] void Finding(const std::string& what);

/// A finding already filed (README.md, "Findings"; the input is in
/// findings/<target>/) whose bug is outside tests/. Returns true, and the
/// caller skips the case, unless FORMATION_FUZZ_KNOWN_FINDINGS is set (the
/// findings tests set it): then it returns false and the caller goes on into
/// the real code, which fails as long as the bug is there. This keeps the
/// corpus regression and the fuzz run green, and looking for other bugs,
/// until the bug is fixed; remove the call with the fix.
bool SkipKnownFinding(const char* id, const std::string& what);

/// One DDS type through Cyclone's own (de)serializer, i.e. what happens to a
/// sample on the wire. Cyclone 0.10.2 has no documented "deserialize these
/// bytes" call in dds.h, but its serdata interface (dds/ddsi/ddsi_serdata.h,
/// installed and exported) is the receive path itself: a DATA submessage's
/// payload goes through ddsi_serdata_from_ser (CDR header check, then
/// dds_stream_normalize: bounds, sequence lengths against their bounds and
/// the buffer, string terminators, booleans, byte order) and dds_take turns
/// the serdata into the application sample with ddsi_serdata_to_sample.
/// Decode() makes exactly these two calls (from_ser_iov is from_ser for one
/// contiguous fragment) with the topic's real sertype, obtained from a topic
/// in a private in-process domain (no peers, no multicast, ephemeral ports).
class CdrCodec {
 public:
  explicit CdrCodec(const dds_topic_descriptor_t& descriptor);
  CdrCodec(const CdrCodec&) = delete;
  CdrCodec& operator=(const CdrCodec&) = delete;

  /// Wire bytes (4-byte encapsulation header + payload) -> *sample, which
  /// must be zero-initialised or hold the contents of a previous Decode.
  /// False when Cyclone rejects the bytes (a real reader would drop them).
  bool Decode(const std::uint8_t* data, std::size_t size, void* sample) const;

  /// Sample -> wire bytes as a writer sends them (native XCDR1 for these
  /// @final types). Empty when Cyclone refuses to serialize the sample
  /// (e.g. a sequence longer than its IDL bound).
  std::vector<std::uint8_t> Encode(const void* sample) const;

  /// Releases what Decode allocated inside *sample (sequence buffers).
  void FreeContents(void* sample) const;

  const dds_topic_descriptor_t& Descriptor() const { return *descriptor_; }
  const ddsi_sertype* Sertype() const { return type_; }

 private:
  const dds_topic_descriptor_t* descriptor_;
  const ddsi_sertype* type_ = nullptr;
};

/// A decoded sample of T whose contents are freed on destruction.
template <class T>
class Decoded {
 public:
  explicit Decoded(const CdrCodec& codec) : codec_(codec) {}
  ~Decoded() { codec_.FreeContents(&sample_); }
  Decoded(const Decoded&) = delete;
  Decoded& operator=(const Decoded&) = delete;

  bool From(const std::uint8_t* data, std::size_t size) {
    return codec_.Decode(data, size, &sample_);
  }
  const T& operator*() const { return sample_; }
  const T* operator->() const { return &sample_; }

 private:
  const CdrCodec& codec_;
  T sample_{};
};

/// The scenario the message targets run against (an integrated scenario with
/// four robots, an obstacle and a constant centre force, as
/// scenarios/integrated_alpha3_obstacle.yaml), parsed once.
const Scenario& ReferenceScenario();

/// Reads the fuzz bytes as a stream of values (zeros once exhausted).
class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  double Double();
  std::size_t Remaining() const { return size_ - pos_; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

/// Checks that the trajectory/events number format (formation_io's own
/// %.10g, see io/src/run_directory.cpp) prints x exactly as
/// std::snprintf("%.10g") does; Finding() otherwise. The world node writes
/// the doubles it receives from the robots through it.
void CheckNumberFormat(double x);

}  // namespace formation::fuzz
