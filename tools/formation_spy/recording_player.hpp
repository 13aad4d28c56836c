// formation_spy serve --recording FILE: a recording (a directory written by
// `record`, or an MCAP file) played back over the same Foxglove WebSocket
// channels as a live run, with play, pause, seek and speed as parameters
// (docs/viewer.md#watching-a-recording). No DDS.
//
// Parameters (getParameters / setParameters / subscribeParameterUpdates):
//   playback.playing  boolean  play / pause
//   playback.speed    number   sim seconds per wall second (0.01 to 1000)
//   playback.time_s   number   the sim time shown; set it to seek
//   playback.start_s, playback.end_s  number  the recording's first and last tick (read only)
// The state at time t is the recording's: the last tick at or before t and
// every robot's last output at or before t (sim times of the samples).
#pragma once

#include <string>

#include "commands.hpp"

namespace formation::spy {

/// What a set of playback parameters asks for.
struct PlaybackState {
  bool playing = true;                ///< advancing
  double speed = 1.0;                 ///< [sim s / wall s]
  double time_s = 0.0;                ///< shown sim time [s]
  double start_s = 0.0, end_s = 0.0;  ///< first and last tick's sim time [s]
};

/// Applies a setParameters body (JSON array) to `state` (a seek is clamped
/// to [start_s, end_s]); returns "" or why it is refused (nothing applied).
std::string ApplyPlaybackParameters(const std::string& body, PlaybackState& state);
/// `state` as a JSON array of {name, value}; `names` selects (empty: all).
std::string PlaybackParameterValues(const PlaybackState& state, const std::string& names);

int RunServeRecording(const ServeOptions& o, runtime::ShutdownSignals& signals);

}  // namespace formation::spy
