// formation_spy: what every subcommand shares — exit codes, errors, the DDS
// options, participant set-up, and formatting of GUIDs, durations and QoS.
#pragma once

#include <dds/dds.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <stdexcept>
#include <string>

#include "formation_dds/duration.hpp"

namespace formation::spy {

using Json = nlohmann::ordered_json;

/// Exit codes of every subcommand (docs/inspection.md).
enum Exit : int {
  kOk = 0,            ///< done
  kFailure = 1,       ///< DDS, I/O or data error
  kUsage = 2,         ///< bad command line or arguments
  kNotFound = 3,      ///< timeout: nothing found / condition not met in time
  kUndecodable = 4,   ///< the topic exists but its type is not one formation_spy can decode
  kInterrupted = 130  ///< SIGINT/SIGTERM before the command could finish its job
};

/// An error with its exit code; main() prints "formation_spy CMD: what()".
class SpyError : public std::runtime_error {
 public:
  SpyError(int code, const std::string& what) : std::runtime_error(what), code_(code) {}
  int code() const noexcept { return code_; }

 private:
  int code_;
};

/// The DDS options shared by the subcommands that join a domain.
struct DdsOptions {
  int domain = 0;              ///< DDS domain id (default $FORMATION_DDS_DOMAIN or 0)
  int max_participants = 101;  ///< loopback config: processes on this host (as loopback.xml)
};

/// Adds --domain and --max-participants to a subcommand.
void AddDdsOptions(CLI::App& app, DdsOptions& options);

/// Sets CYCLONEDDS_URI to the loopback configuration unless it is set (as
/// the nodes do). Call before the first participant is created.
void ConfigureDds(const DdsOptions& options);

/// Seconds (double) -> Duration (infinite stays infinite).
dds::Duration Seconds(double s);

/// "0110a3f2:5e6b7c8d:9e0f1a2b:000001c1" (the GUID as four 32-bit words).
std::string GuidString(const dds_guid_t& guid);

/// A duration as text: "infinite", "1s", "250ms", "100us", "0".
std::string DurationText(dds_duration_t d);
/// A duration for JSON: seconds as a number, or the string "infinite".
Json DurationJson(dds_duration_t d);

/// The QoS policies that decide matching, as JSON:
/// {"reliability": {"kind", "max_blocking_time_s"}, "durability": kind,
///  "history": {"kind", "depth"}, "liveliness": {"kind", "lease_duration_s"},
///  "deadline_s", "ownership", "partitions": [...]}. Policies absent from the
/// QoS object are left out.
Json QosJson(const dds_qos_t* qos);
/// The same, in one short line for the table: "reliable volatile keep_last(1)
/// automatic(1s) deadline(infinite)".
std::string QosLine(const dds_qos_t* qos);

/// Wall-clock now in nanoseconds since the epoch (for records).
long long NowNs();

/// Thrown when stdout is a closed pipe (e.g. `formation_spy echo ... | head`):
/// the reader has what it wanted, main() exits 0.
struct OutputClosed {};

/// Writes one line (a '\n' is added) to stdout and flushes it. Throws
/// OutputClosed on EPIPE, SpyError(kFailure) on other write errors.
void PrintLine(const std::string& line);

}  // namespace formation::spy
