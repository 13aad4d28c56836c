// Who wrote a sample, and what is counted when a sample is refused: the
// participant key a node identifies writers by, the shared rejection
// reasons, and the rejection log. No DDS entity here: the node logic
// (nodes/) uses it without a participant.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <utility>

namespace formation::transport {

/// A DDS participant's GUID prefix + entity id, as in the built-in topics.
using ParticipantKey = std::array<std::uint8_t, 16>;
/// "0110a2f3..." (32 hex digits), for logs.
std::string FormatKey(const ParticipantKey& key);

// Rejection reasons shared by every node (metrics.json and the exit summary
// use these strings).
inline constexpr const char* kImpostor = "impostor";  ///< writer is not the bound owner
inline constexpr const char* kStepFromPast = "step from the past";
inline constexpr const char* kStepFromFuture = "step from the future";
inline constexpr const char* kUnknownRobot = "unknown robot id";  ///< in range, not in the scenario
/// A sample holds a NaN or an infinity (CheckRobotOutput and the other checks).
inline constexpr const char* kNonFiniteValue = "non-finite value";

/// What a content check (convert.hpp's Check*, the topic filters' checks)
/// found in a received sample. Decisions look at `kind` only; `reason` is the
/// text the sample is counted under (RejectionLog, metrics.json) and may be
/// reworded without changing what any node does.
struct ContentVerdict {
  enum class Kind {
    kValid,      ///< nothing wrong with it
    kNonFinite,  ///< a NaN or an infinity in a value (a diverged robot's own state is taken)
    kMalformed,  ///< anything else: out of range, inconsistent, unknown id
  };
  Kind kind = Kind::kValid;
  const char* reason = "";  ///< a static string; "" when valid

  constexpr bool ok() const { return kind == Kind::kValid; }
};

/// A valid sample.
inline constexpr ContentVerdict kValidContent{};
/// A sample with a NaN or an infinity, counted under `reason`.
constexpr ContentVerdict NonFinite(const char* reason = kNonFiniteValue) {
  return {ContentVerdict::Kind::kNonFinite, reason};
}
/// Any other content fault, counted under `reason`.
constexpr ContentVerdict Malformed(const char* reason) {
  return {ContentVerdict::Kind::kMalformed, reason};
}

/// Thread-safe counts of rejected samples per (topic, reason). Count() may be
/// called from Cyclone's receive thread (SampleFilter) and the node's thread.
/// Warnings: the first rejection of a (topic, reason) is logged at once; the
/// following ones at most once per `period` per (topic, reason), with the
/// count since the previous line.
class RejectionLog {
 public:
  explicit RejectionLog(std::chrono::steady_clock::duration period = std::chrono::seconds(1))
      : period_(period) {}

  void Count(const std::string& topic, const std::string& reason, const std::string& detail = "");

  /// Total over every topic and reason.
  long long Total() const;
  /// Count of one (topic, reason).
  long long Get(const std::string& topic, const std::string& reason) const;
  /// {"formation/robot_output": {"impostor": 12, ...}, ...} (sorted, valid JSON).
  std::string Json() const;
  /// "formation/robot_output: impostor 12, non-finite value 3; ..." or "none".
  std::string Summary() const;
  /// Every count: topic -> reason -> count.
  std::map<std::string, std::map<std::string, long long>> Counts() const;

 private:
  struct Entry {
    long long count = 0;
    long long logged = 0;  ///< count at the last warning
    std::chrono::steady_clock::time_point last_log{};
  };
  std::chrono::steady_clock::duration period_;
  mutable std::mutex mutex_;
  std::map<std::pair<std::string, std::string>, Entry> entries_;
};

}  // namespace formation::transport
