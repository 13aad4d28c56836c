// The channels a live-view bridge advertises (formation_spy serve), one list
// for the live bridge and for a recording's playback.
#pragma once

#include <cstdint>
#include <vector>

#include "foxglove_server.hpp"

namespace formation::spy {

/// The channel ids, in advertising order.
enum Channel : int {
  kChWorldTick = 0,
  kChRobotOutput,
  kChObstacles,
  kChMission,
  kChViewState,
  kChCentrePath,
  kChSceneRobots,
  kChSceneAgents,
  kChSceneFormation,
  kChSceneObstacles,
  kChTf,
  kChHistory,  ///< the live run's history (run_history.hpp); not in a playback
};

/// The live bridge's channels: every Channel, in order.
std::vector<foxglove::ChannelSpec> BridgeChannels();
/// A playback's: up to kChTf (a recording is its own history).
std::vector<foxglove::ChannelSpec> PlaybackChannels();

/// Sim time in ns for a time frame or a message stamp; 0 for a time that
/// is not finite or not positive.
std::uint64_t SimNs(double t_s);

}  // namespace formation::spy
