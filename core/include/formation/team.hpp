// The whole team advanced in one process, with exactly the information flow
// of the multi-process system: at each sample every active robot sees the
// states its peers published at the start of the sample and nothing else.
// The single-process simulator and the tests run this; the nodes run the
// same per-robot functions (StepNavigation) on what DDS delivers.
#pragma once

#include <vector>

#include "formation/scenario.hpp"

namespace formation {

/// First sample index at which a fault takes effect: the first k with
/// k * dt >= time_s. Every process computes it the same way.
long long FaultStep(const FaultSpec& fault, double sample_time_s);

/// Something that happened during a sample, for the events file.
struct TeamEvent {
  enum class Kind : std::uint8_t { kRobotLeft, kZoneEntered, kZoneLeft };
  Kind kind = Kind::kRobotLeft;
  long long step = 0;
  int robot_id = 0;
  int obstacle_id = -1;
};

/// Per-robot state of a navigation run, in the order of Scenario::robots.
struct TeamMember {
  int robot_id = 0;
  bool active = true;
  AgentState agent;    ///< on-board navigation state
  CentreState centre;  ///< the robot's own copy of the virtual centre
};

struct TeamState {
  long long step = 0;               ///< index of the next sample to take
  std::vector<TeamMember> members;  ///< all robots, active or not
  std::vector<PeerState> exchange;  ///< what the active robots published at `step`
};

/// Initial state: every robot at rest at its initial position, each with the
/// scenario's initial centre, and the first exchange filled in.
TeamState MakeTeamState(const Scenario& scenario);

/// Advances every active robot by one sample. Faults due at this sample are
/// applied first (the robot leaves before the exchange is read). Events are
/// appended to `events` (cleared first; its capacity is reused).
void StepTeam(const Scenario& scenario, TeamState& state, std::vector<TeamEvent>& events);

/// Rebuilds `state.exchange` from the active members (ascending id).
void PublishExchange(TeamState& state);

}  // namespace formation
