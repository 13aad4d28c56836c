// The bridge's run control (docs/viewer.md#run-control): pause, step one
// sample, resume and the pace of a lockstep run, as Foxglove WebSocket
// parameters, forwarded to the world on "formation/run_control".
//
// Parameters (getParameters / setParameters / subscribeParameterUpdates):
//   run.paused  boolean  true holds the run before its next tick, false resumes
//   run.step    integer  set to n >= 1: release n samples while paused (reads
//                        back the steps requested so far)
//   run.pace    number   sim seconds per wall second; 0 unpaced (reads back
//                        -1 until set: the world's own --pace)
// A set from a client that is not on loopback is refused (an error status)
// unless the bridge was started with --allow-remote-control.
#pragma once

#include <chrono>
#include <memory>
#include <mutex>
#include <string>

#include "formation.h"
#include "formation_dds/participant.hpp"
#include "formation_dds/topic.hpp"
#include "formation_dds/writer.hpp"
#include "formation_transport/barrier.hpp"
#include "foxglove_server.hpp"

namespace formation::spy {

/// Whether a control request from `address` (an IPv4 or IPv6 address as
/// text) is accepted: always with allow_remote, otherwise only from
/// loopback (127.0.0.0/8, ::1, ::ffff:127.0.0.0/104). Unparsable: refused.
bool ControlAllowed(const std::string& address, bool allow_remote);

/// The requested state (what the bridge last wrote), and its parameters.
struct RunControlState {
  bool paused = false;  ///< hold the run before its next tick
  long long steps = 0;  ///< step requests so far
  double pace = -1;     ///< [sim s / wall s]; 0 unpaced; negative: the world's own
};

/// Applies a setParameters body (JSON array) to `state`; returns "" or why
/// it is refused (unknown name, wrong type, out of range: nothing applied).
std::string ApplyRunParameters(const std::string& body, RunControlState& state);
/// The parameters of `state` as a JSON array of {name, value}; `names`
/// (JSON array of strings, empty: all) selects.
std::string RunParameterValues(const RunControlState& state, const std::string& names);
/// Whether a getParameters selection `names` (JSON array of strings; empty
/// or not an array: all) asks for `name`.
bool ParameterWanted(const std::string& names, const std::string& name);

/// The DDS side: announces "bridge" on the barrier and writes the state.
class RunControlService {
 public:
  RunControlService(const dds::Participant& participant, bool allow_remote);
  ~RunControlService();

  /// The server's parameter handler (I/O thread).
  foxglove::ParameterReply Handle(const foxglove::ParameterRequest& request);
  /// Writes the state again if it was ever set and `period` has passed
  /// since (a sample lost to an outsider's burst is replaced); main thread.
  void Refresh();
  RunControlState state() const;

 private:
  void Write();  // under mutex_
  bool allow_remote_;
  transport::Barrier barrier_;
  dds::Topic<formation_msgs_RunControl> topic_;
  dds::Writer<formation_msgs_RunControl> writer_;
  mutable std::mutex mutex_;
  RunControlState state_;
  bool written_ = false;
  std::chrono::steady_clock::time_point last_write_{};
};

}  // namespace formation::spy
