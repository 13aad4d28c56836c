// Fuzz target "mission": bytes on the wire of formation/mission, Cyclone's
// deserializer (fuzz_support.hpp), CheckMission, then what robot_node does
// with an accepted mission: ApplyMission to its navigation model and centre,
// then navigation and integrated on-board steps of robot 1 (formation
// forces, the centre law, waypoints) and its output.
#include <vector>

#include "formation/team.hpp"
#include "formation_transport/convert.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace formation;
namespace tp = formation::transport;

void UseMission(const formation_msgs_Mission& m) {
  const Scenario& s = fuzz::ReferenceScenario();
  constexpr int kSelf = 1;
  OnboardModel model = s.Onboard();
  CentreState centre;
  tp::ApplyMission(m, model.navigation, centre);
  std::vector<PeerState> team;
  for (const RobotSpec& r : s.robots) team.push_back({r.id, r.position_m, Vec2::Zero()});
  AgentState agent = MakeAgentState(s.robots[0].position_m);
  CentreState nav_centre = centre;
  for (int k = 0; k < 3; ++k) StepNavigation(model.navigation, kSelf, team, agent, nav_centre);
  const RobotState pose{s.robots[0].position_m.x(), s.robots[0].position_m.y(), 0.0, 0.0, 0.0};
  OnboardState onboard = MakeOnboardState(pose, centre);
  OnboardOutput o;
  for (long long k : {0LL, 2LL, 3LL, 4LL}) o = StepOnboard(model, kSelf, onboard, {k, pose, team});
  (void)tp::CheckRobotOutput(
      tp::MakeRobotOutput(kSelf, 4, 0.04, onboard.agent, onboard.centre, model.navigation, &o));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fuzz::CdrCodec codec(formation_msgs_Mission_desc);
  fuzz::Decoded<formation_msgs_Mission> mission(codec);
  if (!mission.From(data, size)) return 0;
  if (mission->waypoints._length > 256 ||
      (mission->waypoints._length > 0 && mission->waypoints._buffer == nullptr)) {
    fuzz::Finding("Cyclone delivered a Mission whose waypoints sequence breaks its bound");
  }
  if (!tp::CheckMission(*mission).ok()) return 0;
  UseMission(*mission);
  return 0;
}
