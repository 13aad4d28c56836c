// Conversions between the DDS message types (idl/formation.idl) and the core
// library's types, and the checks every received sample passes before a
// node uses it. Doubles cross the wire unchanged, so a value converted to a
// message and back is the same bits.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "formation.h"
#include "formation/scenario.hpp"
#include "formation/team.hpp"
#include "formation_transport/rejection_log.hpp"

namespace formation::transport {

// ---- Mission (planner -> robots) ------------------------------------------

/// The planner's mission for a scenario: formation parameters, centre law
/// and initial centre. `waypoints` provides the storage the message's
/// sequence points into (it must outlive the message).
formation_msgs_Mission MissionFromScenario(const Scenario& scenario,
                                           std::vector<formation_msgs_Waypoint>& waypoints);

/// Applies a received mission to a robot's navigation model and centre.
void ApplyMission(const formation_msgs_Mission& mission, NavigationModel& model,
                  CentreState& centre);

// ---- Obstacles (world -> robots) ------------------------------------------

formation_msgs_ObstacleSet ObstacleSetFromScenario(const Scenario& scenario,
                                                   std::vector<formation_msgs_Obstacle>& storage);
std::vector<Obstacle> ObstaclesFromMessage(const formation_msgs_ObstacleSet& set);

// ---- Robot outputs (robot -> world, peers) --------------------------------

/// Fills a RobotOutput for step `step` from what the robot published and
/// computed. `inside_mask` has bit j set when the agent is inside obstacle j.
formation_msgs_RobotOutput MakeRobotOutput(int robot_id, long long step, double time_s,
                                           const AgentState& agent, const CentreState& centre,
                                           const NavigationModel& model,
                                           const OnboardOutput* onboard);

/// The navigation state a peer published, as the core's exchange entry.
inline PeerState PeerFromOutput(const formation_msgs_RobotOutput& out) {
  return {out.robot_id, Vec2(out.nav_x_m, out.nav_y_m), Vec2(out.nav_vx_mps, out.nav_vy_mps)};
}

/// The navigation state of a robot's output, as the world relays it.
inline formation_msgs_RelayedState RelayedFromOutput(const formation_msgs_RobotOutput& out) {
  return {out.robot_id, out.step, out.nav_x_m, out.nav_y_m, out.nav_vx_mps, out.nav_vy_mps};
}

/// A relayed state as the core's exchange entry (the same bits as
/// PeerFromOutput of the output it was taken from).
inline PeerState PeerFromRelayed(const formation_msgs_RelayedState& r) {
  return {r.robot_id, Vec2(r.nav_x_m, r.nav_y_m), Vec2(r.nav_vx_mps, r.nav_vy_mps)};
}

/// A robot's sample as formation_sim records it, rebuilt from what the world
/// knows: the true pose at t_k, the robot's previous output (its navigation
/// state and centre copy at t_k) and this step's output (reference, tracking).
/// Shared by world_node and formation_spy rebuild.
MemberSample SampleFromOutputs(int robot_id, const RobotState& pose,
                               const formation_msgs_RobotOutput& prev,
                               const formation_msgs_RobotOutput& now);

/// The events StepTeam / StepRobotTeam emit for one robot at sample k
/// (zone entered or left; with `with_modes`, a tracking mode switch),
/// derived from its two consecutive outputs; appended to `events`.
void AppendOutputEvents(const NavigationModel& model, bool with_modes, long long k, int robot_id,
                        const formation_msgs_RobotOutput& prev,
                        const formation_msgs_RobotOutput& now, std::vector<TeamEvent>& events);

/// Bit j set when the agent is inside obstacle j's influence zone (phase 1).
std::uint16_t InsideMask(const NavigationModel& model, const AgentState& agent);

// ---- Validation -------------------------------------------------------------

/// What is wrong with a received sample, if anything (ContentVerdict: the
/// kind decides, the reason is counted). `finite` false: NaN and infinities
/// are not looked at (RobotOutputCheck).
ContentVerdict CheckRobotOutput(const formation_msgs_RobotOutput& out, bool finite = true);
/// `finite` false: the poses' and relayed states' values are not looked at.
ContentVerdict CheckWorldTick(const formation_msgs_WorldTick& tick, bool finite = true);
/// Why a tick's relayed states (exchange relay) are not the relay of its
/// step (kValidContent: they are, or there are none): each of a robot in
/// `sorted_ids` (the scenario's, ascending and distinct), at most once, of step
/// tick.step - 1, and together exactly the robots the tick shows active.
/// Values: CheckWorldTick. Allocates nothing after its first call on a
/// thread (it runs on every robot's receive path, once per tick).
ContentVerdict CheckRelayedStates(const formation_msgs_WorldTick& tick,
                                  std::span<const int> sorted_ids);
ContentVerdict CheckMission(const formation_msgs_Mission& mission);
ContentVerdict CheckObstacleSet(const formation_msgs_ObstacleSet& set);

}  // namespace formation::transport
