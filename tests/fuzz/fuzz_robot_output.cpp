// Fuzz target "robot_output": bytes on the wire of formation/robot_output,
// Cyclone's deserializer (fuzz_support.hpp), CheckRobotOutput, then what the
// receivers do with an accepted sample:
//   - world_node: the sample it records (SampleFromOutputs), its trajectory
//     row (through formation_io's number format, checked against %.10g for
//     every double of the sample), and the robot's dynamics integrated with
//     its torques;
//   - robot_node: the peer's navigation state in the exchange of one
//     navigation step and one integrated on-board step of robot 1.
#include <algorithm>
#include <vector>

#include "formation/team.hpp"
#include "formation_io/run_recorder.hpp"
#include "formation_transport/convert.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace formation;
namespace tp = formation::transport;

void AsTheWorld(const formation_msgs_RobotOutput& o) {
  const Scenario& s = fuzz::ReferenceScenario();
  for (double x :
       {o.time_s, o.nav_x_m, o.nav_y_m, o.nav_vx_mps, o.nav_vy_mps, o.centre_x_m, o.centre_y_m,
        o.centre_vx_mps, o.centre_vy_mps, o.ref_x_m, o.ref_y_m, o.ref_theta_rad, o.rho_e_m,
        o.phi_e_rad, o.theta_e_rad, o.tau_left_Nm, o.tau_right_Nm}) {
    fuzz::CheckNumberFormat(x);
  }
  // What the world records of it (LockstepCollector::FinishStep), as this
  // step's output and as the previous one.
  const RobotState pose{s.robots[0].position_m.x(), s.robots[0].position_m.y(), 0.0, 0.0, 0.0};
  const MemberSample m = tp::SampleFromOutputs(o.robot_id, pose, o, o);
  const io::TrajectoryRow row = io::RobotRow(o.time_s, m);
  (void)row;
  (void)io::ModeName(o.mode);
  for (std::size_t j = 0; j < 16; ++j) (void)((o.inside_mask >> j) & 1u);
  const WheelTorques torques{o.tau_left_Nm, o.tau_right_Nm};
  (void)IntegrateRobot(s, o.robot_id, pose, torques, 0.0);
}

void AsAPeer(const formation_msgs_RobotOutput& o) {
  const Scenario& s = fuzz::ReferenceScenario();
  constexpr int kSelf = 1;
  if (o.robot_id == kSelf) return;  // robot_node ignores its own outputs
  std::vector<PeerState> team{{kSelf, s.robots[0].position_m, Vec2::Zero()}, tp::PeerFromOutput(o)};
  std::sort(team.begin(), team.end(),
            [](const PeerState& a, const PeerState& b) { return a.robot_id < b.robot_id; });
  AgentState agent = MakeAgentState(s.robots[0].position_m);
  CentreState centre = s.centre_initial;
  StepNavigation(s.navigation, kSelf, team, agent, centre);
  OnboardModel model = s.Onboard();
  const RobotState pose{s.robots[0].position_m.x(), s.robots[0].position_m.y(), 0.0, 0.0, 0.0};
  OnboardState onboard = MakeOnboardState(pose, s.centre_initial);
  for (long long k : {0LL, 2LL, 3LL}) (void)StepOnboard(model, kSelf, onboard, {k, pose, team});
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fuzz::CdrCodec codec(formation_msgs_RobotOutput_desc);
  fuzz::Decoded<formation_msgs_RobotOutput> out(codec);
  if (!out.From(data, size)) return 0;
  if (!tp::CheckRobotOutput(*out).ok()) return 0;
  AsTheWorld(*out);
  AsAPeer(*out);
  return 0;
}
