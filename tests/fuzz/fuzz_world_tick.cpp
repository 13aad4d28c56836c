// Fuzz target "world_tick": bytes on the wire of formation/world_tick, as a
// robot receives them: Cyclone's deserializer (fuzz_support.hpp), then
// CheckWorldTick and the check of relayed states (WorldTickCheck), then what
// robot_node does with an accepted tick (its own pose and the team's
// membership from the poses, the peers' states from the relayed ones when
// the tick has them, one on-board step of the integrated pipeline and of the
// navigation layer, its output). Robot 1 of the reference scenario; a robot
// accepts any step on its first tick.
#include <algorithm>
#include <vector>

#include "formation/team.hpp"
#include "formation_transport/convert.hpp"
#include "formation_transport/hostile.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace formation;
namespace tp = formation::transport;

constexpr int kSelf = 1;

void UseTick(const formation_msgs_WorldTick& t) {
  const Scenario& s = fuzz::ReferenceScenario();
  const std::vector<formation_msgs_RobotPose> poses(t.robots._buffer,
                                                    t.robots._buffer + t.robots._length);
  const formation_msgs_RobotPose* self = nullptr;
  for (const auto& p : poses) {
    if (p.robot_id == kSelf) self = &p;
  }
  if (!self || !self->active) return;  // robot_node: throws / leaves
  OnboardModel model = s.Onboard();
  const RobotState start{s.robots[0].position_m.x(), s.robots[0].position_m.y(),
                         s.robots[0].heading_rad, 0, 0};
  OnboardState onboard = MakeOnboardState(start, s.centre_initial);
  std::vector<PeerState> team;
  if (t.relayed._length > 0) {  // exchange relay: exactly the active robots (checked)
    for (std::uint32_t i = 0; i < t.relayed._length; ++i) {
      const formation_msgs_RelayedState& r = t.relayed._buffer[i];
      team.push_back(r.robot_id == kSelf ? PeerState{kSelf, onboard.agent.p_m, onboard.agent.v_mps}
                                         : tp::PeerFromRelayed(r));
    }
  } else {
    for (const auto& p : poses) {
      if (!p.active) continue;
      if (p.robot_id == kSelf) {
        team.push_back({p.robot_id, onboard.agent.p_m, onboard.agent.v_mps});
      } else {
        team.push_back({p.robot_id, Vec2(p.x_m, p.y_m), Vec2::Zero()});
      }
    }
  }
  std::sort(team.begin(), team.end(),
            [](const PeerState& a, const PeerState& b) { return a.robot_id < b.robot_id; });
  const RobotState pose{self->x_m, self->y_m, self->theta_rad, self->v_mps, self->omega_radps};
  const double dt = s.navigation.sample_time_s;
  const OnboardOutput o = StepOnboard(model, kSelf, onboard, {t.step, pose, team});
  const formation_msgs_RobotOutput out =
      tp::MakeRobotOutput(kSelf, t.step, static_cast<double>(t.step) * dt, onboard.agent,
                          onboard.centre, model.navigation, &o);
  (void)tp::CheckRobotOutput(out);

  AgentState agent = MakeAgentState(Vec2(self->x_m, self->y_m));
  CentreState centre = s.centre_initial;
  StepNavigation(model.navigation, kSelf, team, agent, centre);
  (void)HighestZonePhase(model.navigation, agent);
  (void)tp::InsideMask(model.navigation, agent);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fuzz::CdrCodec codec(formation_msgs_WorldTick_desc);
  fuzz::Decoded<formation_msgs_WorldTick> tick(codec);
  if (!tick.From(data, size)) return 0;
  // What Cyclone guarantees a reader: the length is within the IDL bound and
  // backed by a buffer.
  if (tick->robots._length > 1024 ||
      (tick->robots._length > 0 && tick->robots._buffer == nullptr)) {
    fuzz::Finding("Cyclone delivered a WorldTick whose robots sequence breaks its bound");
  }
  if (tick->relayed._length > 1024 ||
      (tick->relayed._length > 0 && tick->relayed._buffer == nullptr)) {
    fuzz::Finding("Cyclone delivered a WorldTick whose relayed sequence breaks its bound");
  }
  static const auto check = tp::WorldTickCheck(fuzz::ReferenceScenario());
  if (!check(*tick).ok()) return 0;
  UseTick(*tick);
  return 0;
}
