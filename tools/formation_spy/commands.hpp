// The subcommands of formation_spy: options (filled by CLI11 in main.cpp) and
// entry points. Each Run* returns an exit code (common.hpp) or throws
// SpyError / dds::DdsError.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common.hpp"
#include "formation_dds/participant.hpp"
#include "formation_dds/waitset.hpp"
#include "formation_runtime/node_runtime.hpp"

namespace formation::spy {

/// A participant on the run's domain, a guard condition triggered by
/// SIGINT/SIGTERM and a waitset with that guard attached (tag kStopTag).
class Session {
 public:
  static constexpr dds_attach_t kStopTag = 0;
  Session(const DdsOptions& options, runtime::ShutdownSignals& signals);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  dds::Participant& participant() { return participant_; }
  dds::WaitSet& waitset() { return waitset_; }
  bool Stopped() const { return signals_.Requested(); }
  int domain() const { return domain_; }

  /// Waits until something attached triggers, the stop guard fires or
  /// `timeout` passes.
  void Wait(dds::Duration timeout);

 private:
  runtime::ShutdownSignals& signals_;
  int domain_;
  dds::Participant participant_;
  dds::GuardCondition stop_;
  dds::WaitSet waitset_;
};

struct ListOptions {
  DdsOptions dds;
  double timeout_s = 1.0;
  bool json = false;
  bool include_self = false;
};
void AddListOptions(CLI::App& app, ListOptions& o);
int RunList(const ListOptions& o, runtime::ShutdownSignals& signals);

struct EchoOptions {
  DdsOptions dds;
  std::string topic;
  int robot = -1;
  bool robot_set = false;
  double rate_hz = 0.0;
  long long count = 0;
  double timeout_s = 10.0;
  bool best_effort = false;
  bool states = false;
};
void AddEchoOptions(CLI::App& app, EchoOptions& o);
int RunEcho(const EchoOptions& o, runtime::ShutdownSignals& signals);

struct WaitForOptions {
  DdsOptions dds;
  int count = 0;
  double timeout_s = 30.0;
  std::string by = "ready";
  bool quiet = false;
};
void AddWaitForOptions(CLI::App& app, WaitForOptions& o);
int RunWaitFor(const WaitForOptions& o, runtime::ShutdownSignals& signals);

struct RecordOptions {
  DdsOptions dds;
  std::string dir;
  double duration_s = 0.0;
  bool until_done = false;
  std::vector<std::string> topics;
  bool force = false;
  bool quiet = false;
  std::string format = "jsonl";  ///< "jsonl" (a directory) or "mcap" (one file)
  bool scene = false;            ///< mcap: the scene channels too (mcap_scene.hpp)
  double scene_rate_hz = 10.0;   ///< scene messages per sim second [Hz]
  std::string scenario;          ///< optional scenario (charge q, footprint) for the scene
};
void AddRecordOptions(CLI::App& app, RecordOptions& o);
int RunRecord(const RecordOptions& o, runtime::ShutdownSignals& signals);

struct RebuildOptions {
  std::string recording;
  std::string scenario;
  std::string out;
  bool no_plots = false;
  bool realtime = false;
  bool force = false;  ///< replace an existing run directory
};
void AddRebuildOptions(CLI::App& app, RebuildOptions& o);
int RunRebuild(const RebuildOptions& o);

struct ReplayOptions {
  DdsOptions dds;
  std::string recording;
  double rate = 1.0;
  std::string clock = "source";
  double lease_s = 1.0;
  std::vector<std::string> topics;
  std::vector<int> skip_robots;
  bool lockstep = false;
  int min_readers = 0;
  double timeout_s = 10.0;
  double linger_s = 1.0;
  bool quiet = false;
};
void AddReplayOptions(CLI::App& app, ReplayOptions& o);
int RunReplay(const ReplayOptions& o, runtime::ShutdownSignals& signals);

struct ConvertOptions {
  std::string in;
  std::string out;
  bool force = false;
  bool scene = false;           ///< to MCAP: the scene channels too (mcap_scene.hpp)
  double scene_rate_hz = 10.0;  ///< scene messages per sim second [Hz]
  std::string scenario;         ///< optional scenario (charge q, footprint) for the scene
};
void AddConvertOptions(CLI::App& app, ConvertOptions& o);
int RunConvert(const ConvertOptions& o);

struct ServeOptions {
  DdsOptions dds;
  int port = 8765;                 ///< TCP port of the page and the WebSocket
  std::string bind = "127.0.0.1";  ///< listen address
  std::string scenario;            ///< optional scenario file (charge q, robot ids)
  double scene_rate_hz = 20.0;     ///< derived channels rebuilt at most this often [Hz]
  int max_clients = 64;            ///< WebSocket clients at once
  int client_queue_kib = 1024;     ///< per-client send queue bound [KiB]
  double stall_timeout_s = 5.0;    ///< a client over the bound this long is dropped [s]
  bool reliable = false;           ///< reliable world_tick/robot_output readers
  double duration_s = 0.0;         ///< stop after this long [s] (0: until a signal)
  bool until_done = false;         ///< stop once the world is gone
  bool quiet = false;
  bool allow_remote_control = false;  ///< accept run control from non-loopback clients
  std::string recording;              ///< serve this recording (directory or MCAP) instead
};
void AddServeOptions(CLI::App& app, ServeOptions& o);
int RunServe(const ServeOptions& o, runtime::ShutdownSignals& signals);

/// Checks a --topics list against the project topics (throws SpyError
/// kUsage); empty means all.
std::vector<const struct TopicSpec*> SelectTopics(const std::vector<std::string>& names);

}  // namespace formation::spy
