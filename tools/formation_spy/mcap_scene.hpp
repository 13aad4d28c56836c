// The scene channels of an MCAP recording (`record --format mcap --scene`,
// `convert --scene`; docs/inspection.md#scene-channels): the live bridge's
// scene/robots, scene/agents, scene/formation, scene/obstacles (Foxglove's
// foxglove.SceneUpdate) and tf (foxglove.FrameTransforms), derived from the
// recorded samples as the bridge derives them (scene_view.hpp), so that
// Foxglove's 3D panel shows a recording as it shows a live run.
#pragma once

#include <cstdint>
#include <string>

#include "common.hpp"
#include "recording.hpp"
#include "scene_view.hpp"

namespace formation::spy {

namespace mcap {
class Writer;
}

struct SceneChannelParams {
  double rate_hz = 10.0;            ///< scene messages per second of sim time [Hz]
  double charge_C = 1.0;            ///< agent charge q for r* [C]
  double footprint_radius_m = 0.0;  ///< robot bodies (0: none drawn) [m]
};

/// Loads charge and footprint from a scenario file ("": the defaults).
/// Throws SpyError(kUsage) naming the file on a bad scenario.
SceneChannelParams SceneParamsFromScenario(const std::string& scenario_path, double rate_hz);

/// Follows the recorded samples and writes the scene channels into an MCAP
/// writer: after the first world_tick and then after the first tick at or
/// past each multiple of 1 / rate_hz of sim time, one message per scene
/// channel, log time = that tick's, publish time = its sim time.
class McapScene {
 public:
  McapScene(mcap::Writer& writer, const SceneChannelParams& params);
  /// A record of `topic` (as RecordingReader gives it), logged at log_ns.
  void Add(const std::string& topic, const RecordedSample& s, std::uint64_t log_ns);
  long long messages() const { return messages_; }

 private:
  void Write(std::uint64_t log_ns);
  mcap::Writer& writer_;
  SceneChannelParams params_;
  scene::RunView view_;
  std::uint16_t robots_ = 0, agents_ = 0, formation_ = 0, obstacles_ = 0, tf_ = 0;
  std::uint32_t sequence_ = 0;
  double next_s_ = 0.0;  ///< sim time of the next scene [s]
  bool written_ = false;
  long long messages_ = 0;
};

}  // namespace formation::spy
