// Fuzz target "obstacles": bytes on the wire of formation/obstacles,
// Cyclone's deserializer (fuzz_support.hpp), CheckObstacleSet, then what
// robot_node does with an accepted set: ObstaclesFromMessage into its
// navigation model, then navigation and integrated on-board steps of robot 1
// (distance to every boundary, the rotating field, the zone phases), the
// inside mask and its output.
#include <vector>

#include "formation/team.hpp"
#include "formation_transport/convert.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace formation;
namespace tp = formation::transport;

void UseObstacles(const formation_msgs_ObstacleSet& set) {
  const Scenario& s = fuzz::ReferenceScenario();
  constexpr int kSelf = 1;
  OnboardModel model = s.Onboard();
  model.navigation.obstacles = tp::ObstaclesFromMessage(set);
  if (model.navigation.obstacles.size() > static_cast<std::size_t>(kMaxObstacles)) {
    fuzz::Finding("an accepted obstacle set has more obstacles than AgentState::contacts");
  }
  std::vector<PeerState> team;
  for (const RobotSpec& r : s.robots) team.push_back({r.id, r.position_m, Vec2::Zero()});
  AgentState agent = MakeAgentState(s.robots[0].position_m);
  CentreState centre = s.centre_initial;
  for (int k = 0; k < 3; ++k) StepNavigation(model.navigation, kSelf, team, agent, centre);
  (void)HighestZonePhase(model.navigation, agent);
  (void)tp::InsideMask(model.navigation, agent);
  const RobotState pose{s.robots[0].position_m.x(), s.robots[0].position_m.y(), 0.0, 0.0, 0.0};
  OnboardState onboard = MakeOnboardState(pose, s.centre_initial);
  OnboardOutput o;
  for (long long k : {0LL, 2LL, 3LL}) o = StepOnboard(model, kSelf, onboard, {k, pose, team});
  (void)tp::CheckRobotOutput(
      tp::MakeRobotOutput(kSelf, 3, 0.03, onboard.agent, onboard.centre, model.navigation, &o));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fuzz::CdrCodec codec(formation_msgs_ObstacleSet_desc);
  fuzz::Decoded<formation_msgs_ObstacleSet> set(codec);
  if (!set.From(data, size)) return 0;
  if (set->obstacles._length > 16 ||
      (set->obstacles._length > 0 && set->obstacles._buffer == nullptr)) {
    fuzz::Finding("Cyclone delivered an ObstacleSet whose sequence breaks its bound");
  }
  if (!tp::CheckObstacleSet(*set).ok()) return 0;
  UseObstacles(*set);
  return 0;
}
