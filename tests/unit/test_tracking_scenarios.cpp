// The tracking-only scenarios (paper Section IV-B, Fig. 5) through the real
// pipeline: scenario file -> MakeRobotTeamState -> StepRobotTeam, i.e. the
// reference of UnicycleReferenceAt, the tracker sampled every 0.01 s and the
// torques held while the world integrates (docs/tracking.md, section 9).
// The checks are the paper's properties and bounds from the law, not
// numbers recorded from a run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "formation/team.hpp"
#include "formation/tracking.hpp"
#include "formation_io/scenario_file.hpp"
#include "test_support.hpp"

namespace formation {
namespace {

using test::kPi;
/// The paper's saturation limits on |v| [m/s] and |omega| [rad/s].
constexpr double kPaperVelocityLimit = 4.5;

struct Sample {
  double t_s = 0.0;
  RobotState pose;  ///< true state at the start of the sample
  Reference reference;
  TrackingOutput tracking;
};

struct RunRecord {
  std::vector<Sample> samples;
  int switch_events = 0;  ///< kModeSwitch events of the team
  int tracker_switches = 0;
  RobotState final_pose;
};

// Runs a one-robot tracking scenario as the simulator does.
RunRecord RunScenario(const Scenario& scenario) {
  RunRecord run;
  const OnboardModel onboard = scenario.Onboard();
  RobotTeamState state = MakeRobotTeamState(scenario);
  std::vector<TeamEvent> events;
  std::vector<MemberSample> samples;
  const double dt = scenario.navigation.sample_time_s;
  while (state.step < scenario.StepCount()) {
    const double t = static_cast<double>(state.step) * dt;
    StepRobotTeam(scenario, onboard, state, events, samples);
    for (const TeamEvent& e : events) {
      if (e.kind == TeamEvent::Kind::kModeSwitch) ++run.switch_events;
    }
    EXPECT_EQ(samples.size(), 1u);
    const MemberSample& m = samples.front();
    run.samples.push_back({t, m.pose, m.out.reference, m.out.tracking});
  }
  run.tracker_switches = state.members.front().onboard.tracker.mode_switches;
  run.final_pose = state.members.front().pose;
  return run;
}

Scenario Load(const char* name) {
  return io::LoadScenario(test::SourcePath(std::string("scenarios/") + name));
}

// Properties every tracking run has: the velocity limits hold at every
// sample (and are the paper's), and the switch count agrees with the events.
void ExpectCommonProperties(const Scenario& scenario, const RunRecord& run) {
  EXPECT_EQ(scenario.kind, ScenarioKind::kTracking);
  EXPECT_DOUBLE_EQ(scenario.navigation.sample_time_s, 0.01);  // the paper's sample time
  EXPECT_LE(scenario.robot.max_speed_mps, kPaperVelocityLimit);
  EXPECT_LE(scenario.robot.max_turn_rate_radps, kPaperVelocityLimit);
  double max_v = 0.0;
  double max_w = 0.0;
  for (const Sample& s : run.samples) {
    max_v = std::max(max_v, std::abs(s.pose.v_mps));
    max_w = std::max(max_w, std::abs(s.pose.omega_radps));
  }
  max_v = std::max(max_v, std::abs(run.final_pose.v_mps));
  max_w = std::max(max_w, std::abs(run.final_pose.omega_radps));
  EXPECT_LE(max_v, kPaperVelocityLimit);
  EXPECT_LE(max_w, kPaperVelocityLimit);
  EXPECT_EQ(run.switch_events, run.tracker_switches);
}

double PositionError(const Sample& s) {
  return std::hypot(s.pose.x_m - s.reference.x_m, s.pose.y_m - s.reference.y_m);
}

// Fig. 5 ("v_r < 0"): the robot faces away from the reference's direction of
// travel and backs along it (Eq. 13); rho_e and phi_e converge with theta_e
// near pi; once the reference stops, the heading mode (Eq. 14) turns the
// robot through pi and theta_e ends near 0.
TEST(TrackingScenarios, Fig5ReverseTracking) {
  const Scenario scenario = Load("fig5_reverse_tracking.yaml");
  const TrackingParams& tp = scenario.tracking;
  const double t_stop = scenario.reference.stop_time_s;
  ASSERT_LT(t_stop, scenario.duration_s);
  const RunRecord run = RunScenario(scenario);
  ExpectCommonProperties(scenario, run);
  ASSERT_FALSE(run.samples.empty());

  // The case is the paper's: the reference drives forwards along theta_d and
  // the robot starts facing the other way, so the rule picks reverse.
  EXPECT_GT(ReferenceSpeed(run.samples.front().reference), 0.0);
  EXPECT_NEAR(std::abs(run.samples.front().tracking.theta_e_rad), kPi, 1e-9);
  EXPECT_EQ(run.samples.front().tracking.mode, TrackingMode::kReverse);

  // Moving phase, after the transient. The transient is the reaching phase
  // (T_i = ln(1 + q_i |s_i(0)| / p_i) / q_i, a few tenths of a second) plus
  // the decay of rho_e on the surface from |rho_e(0)| to the deadband at rate
  // k1 (ln(|rho_e(0)| / deadband) / k1); we allow twice that sum, capped at
  // half the moving phase.
  const Sample& first = run.samples.front();
  double reach = 0.0;
  for (int i = 0; i < 2; ++i) {
    reach = std::max(
        reach,
        std::log(1.0 + tp.q_diag[i] * std::abs(first.tracking.s[i]) / tp.p_diag[i]) / tp.q_diag[i]);
  }
  const double decay =
      std::log(std::max(PositionError(first), tp.rho_deadband_m) / tp.rho_deadband_m) /
      std::min(tp.k1_per_s, tp.k2_per_s);
  const double t_transient = std::min(2.0 * (reach + decay), 0.5 * t_stop);
  int moving_samples = 0;
  double max_rho_e = 0.0;
  double max_phi_e = 0.0;
  double max_theta_from_pi = 0.0;
  double max_signed_speed = -1e9;
  bool always_reverse = true;
  for (const Sample& s : run.samples) {
    if (s.t_s < t_transient || s.t_s >= t_stop) continue;
    ++moving_samples;
    max_rho_e = std::max(max_rho_e, std::abs(s.tracking.rho_e_m));
    max_phi_e = std::max(max_phi_e, std::abs(s.tracking.phi_e_rad));
    max_theta_from_pi =
        std::max(max_theta_from_pi, std::abs(WrapToPi(s.tracking.theta_e_rad - kPi)));
    max_signed_speed = std::max(max_signed_speed, s.pose.v_mps);
    always_reverse = always_reverse && s.tracking.mode == TrackingMode::kReverse;
  }
  ASSERT_GT(moving_samples, 100);
  // rho_e and phi_e are brought inside the tracker's own deadbands ...
  EXPECT_LT(max_rho_e, tp.rho_deadband_m);
  EXPECT_LT(max_phi_e, tp.phi_deadband_rad);
  // ... while theta_e stays near pi: k3 = 0.002 does not regulate the
  // heading (the paper: the position laws "fail to reduce the heading
  // error"), the non-holonomic constraint keeps it along the path. pi/4 is
  // well inside the reverse half plane cos(theta_e) < 0.
  EXPECT_LT(max_theta_from_pi, 0.25 * kPi);
  EXPECT_TRUE(always_reverse);
  EXPECT_LT(max_signed_speed, 0.0);  // the robot backs: v_r < 0

  // Stopped: the heading mode is entered and theta_e decays at rate k3 once
  // s_theta = 0, from at most pi to the band phi_deadband (the tracker's
  // angular resolution) within ln(pi / band) / k3; one second more for the
  // reaching phase and the turn-rate limit.
  const double band = tp.phi_deadband_rad;
  const double t_settled = t_stop + std::log(kPi / band) / tp.k3_heading_per_s + 1.0;
  ASSERT_LT(t_settled, scenario.duration_s);
  bool heading_entered = false;
  double max_theta_e_settled = 0.0;
  for (const Sample& s : run.samples) {
    if (s.t_s < t_stop) continue;
    EXPECT_TRUE(s.reference.stationary);
    heading_entered = heading_entered || s.tracking.mode == TrackingMode::kHeading;
    if (s.t_s >= t_settled) {
      EXPECT_EQ(s.tracking.mode, TrackingMode::kHeading) << "t = " << s.t_s;
      max_theta_e_settled = std::max(max_theta_e_settled, std::abs(s.tracking.theta_e_rad));
    }
  }
  EXPECT_TRUE(heading_entered);
  EXPECT_LT(max_theta_e_settled, band);
  const Sample& last = run.samples.back();
  EXPECT_LT(std::abs(last.tracking.rho_e_m), tp.rho_deadband_m);
  EXPECT_LT(std::abs(last.tracking.phi_e_rad), tp.phi_deadband_rad);
  // The heading mode stops the robot: what is left is the sampled sgn
  // cycle, amplitude p1 dt / (2 - q1 dt) < p1 dt (docs/tracking.md, 9).
  EXPECT_LT(std::abs(last.pose.v_mps), tp.p_diag.x() * scenario.navigation.sample_time_s);

  // The paper's sequence is reverse -> heading: one switch. Allow one
  // excursion out of the deadband and back (two more), no chattering.
  EXPECT_GE(run.tracker_switches, 1);
  EXPECT_LE(run.tracker_switches, 3);
}

// v_r > 0: the forward law (Eq. 12) on a circle; the error converges and
// stays small, the robot drives forwards with theta_e near 0.
TEST(TrackingScenarios, ForwardTracking) {
  const Scenario scenario = Load("forward_tracking.yaml");
  const TrackingParams& tp = scenario.tracking;
  const RunRecord run = RunScenario(scenario);
  ExpectCommonProperties(scenario, run);
  ASSERT_FALSE(run.samples.empty());
  EXPECT_GT(ReferenceSpeed(run.samples.front().reference), 0.0);
  EXPECT_GT(std::cos(run.samples.front().tracking.theta_e_rad), 0.0);
  EXPECT_EQ(run.samples.front().tracking.mode, TrackingMode::kForward);

  // Second half of the run: steady tracking. The deadband is the tracker's
  // resolution; in steady tracking the error is set by the O(p dt) sampled
  // chattering, far below it, so a fifth of it is asked (as in the
  // TrackingConvergence tests).
  const double t_half = 0.5 * scenario.duration_s;
  double late_error = 0.0;
  double late_theta_e = 0.0;
  double late_min_speed = 1e9;
  for (const Sample& s : run.samples) {
    EXPECT_NE(s.tracking.mode, TrackingMode::kHeading);  // the reference never stops
    if (s.t_s < t_half) continue;
    late_error = std::max(late_error, PositionError(s));
    late_theta_e = std::max(late_theta_e, std::abs(s.tracking.theta_e_rad));
    late_min_speed = std::min(late_min_speed, s.pose.v_mps);
    EXPECT_EQ(s.tracking.mode, TrackingMode::kForward);
  }
  EXPECT_LT(late_error, 0.2 * tp.rho_deadband_m);
  EXPECT_LT(late_error, 0.1 * PositionError(run.samples.front()));
  EXPECT_LT(late_theta_e, 0.05);
  EXPECT_GT(late_min_speed, 0.0);
  // The paper's sequence has no switch; allow one excursion (two).
  EXPECT_LE(run.tracker_switches, 2);
}

// Point stabilisation: the position errors enter their deadbands, then the
// heading mode aligns the robot.
TEST(TrackingScenarios, PointStabilisation) {
  const Scenario scenario = Load("point_stabilisation.yaml");
  const TrackingParams& tp = scenario.tracking;
  const RunRecord run = RunScenario(scenario);
  ExpectCommonProperties(scenario, run);
  ASSERT_FALSE(run.samples.empty());
  EXPECT_TRUE(run.samples.front().reference.stationary);
  EXPECT_NE(run.samples.front().tracking.mode, TrackingMode::kHeading);
  const Sample& last = run.samples.back();
  EXPECT_EQ(last.tracking.mode, TrackingMode::kHeading);
  EXPECT_LT(std::abs(last.tracking.rho_e_m), tp.rho_deadband_m);
  EXPECT_LT(std::abs(last.tracking.phi_e_rad), tp.phi_deadband_rad);
  EXPECT_LT(std::abs(last.tracking.theta_e_rad), tp.phi_deadband_rad);
  EXPECT_LT(std::abs(last.pose.v_mps), tp.p_diag.x() * scenario.navigation.sample_time_s);
  // Position mode -> heading mode: one switch; allow one excursion (two more).
  EXPECT_GE(run.tracker_switches, 1);
  EXPECT_LE(run.tracker_switches, 3);
}

// A reference driving backwards is the same motion as the reference with
// theta_d + pi driving forwards. With direction_from_travel the tracker sees
// the same direction of travel in both, so while the reference moves the
// robot's motion is the same (the laws differ only by the rounding of the
// heading error), for a robot facing either way.
TEST(TrackingScenarios, ReversingReferenceIsTrackedLikeItsRelabelling) {
  const Scenario base = Load("fig5_reverse_tracking.yaml");
  const double t_stop = base.reference.stop_time_s;
  for (const double robot_heading : {0.0, kPi}) {
    SCOPED_TRACE(testing::Message() << "robot heading " << robot_heading);
    Scenario forward = base;
    forward.robots.front().heading_rad = robot_heading;
    forward.duration_s = t_stop;
    Scenario backward = forward;
    backward.reference.start.theta_rad = forward.reference.start.theta_rad + kPi;
    backward.reference.v_mps = -forward.reference.v_mps;
    backward.reference.omega_radps = forward.reference.omega_radps;
    const RunRecord a = RunScenario(forward);
    const RunRecord b = RunScenario(backward);
    ASSERT_EQ(a.samples.size(), b.samples.size());
    EXPECT_LT(ReferenceSpeed(b.samples.front().reference), 0.0);
    double max_pose_difference = 0.0;
    for (size_t k = 0; k < a.samples.size(); ++k) {
      const Sample& sa = a.samples[k];
      const Sample& sb = b.samples[k];
      ASSERT_NEAR(sa.reference.x_m, sb.reference.x_m, 1e-9);
      ASSERT_NEAR(sa.reference.y_m, sb.reference.y_m, 1e-9);
      EXPECT_EQ(sa.tracking.mode, sb.tracking.mode) << "t = " << sa.t_s;
      // theta_e is reported from theta_d, which differs by pi.
      EXPECT_NEAR(std::abs(WrapToPi(sa.tracking.theta_e_rad - sb.tracking.theta_e_rad)), kPi, 1e-6);
      max_pose_difference = std::max({max_pose_difference, std::abs(sa.pose.x_m - sb.pose.x_m),
                                      std::abs(sa.pose.y_m - sb.pose.y_m),
                                      std::abs(WrapToPi(sa.pose.theta_rad - sb.pose.theta_rad))});
    }
    EXPECT_LT(max_pose_difference, 1e-6);
    EXPECT_EQ(a.tracker_switches, b.tracker_switches);
    // Facing the direction of travel the robot drives forwards, facing away
    // it backs: no switch while the reference moves.
    EXPECT_EQ(a.tracker_switches, 0);
    const TrackingMode expected =
        robot_heading == 0.0 ? TrackingMode::kReverse : TrackingMode::kForward;
    EXPECT_EQ(a.samples.back().tracking.mode, expected);
  }
}

// The failure this replaced (docs/tracking.md, section 6): with the printed
// rule cos(theta_e) < 0 and a reference driving backwards, each law's heading
// attractor lies where the rule selects the other law, so the mode switches
// persistently at theta_e = +-pi/2 and the error is never brought into the
// deadband while the reference moves. Not a sampling effect.
TEST(TrackingScenarios, PrintedDirectionRuleChattersOnAReversingReference) {
  Scenario scenario = Load("fig5_reverse_tracking.yaml");
  const double t_stop = scenario.reference.stop_time_s;
  scenario.duration_s = t_stop;
  scenario.reference.start.theta_rad += kPi;  // same path, driven backwards
  scenario.reference.v_mps = -scenario.reference.v_mps;
  scenario.robots.front().heading_rad = scenario.reference.start.theta_rad + kPi;
  scenario.tracking.direction_from_travel = false;
  const RunRecord run = RunScenario(scenario);
  double late_min_error = 1e9;
  for (const Sample& s : run.samples) {
    if (s.t_s >= 0.5 * t_stop) late_min_error = std::min(late_min_error, PositionError(s));
  }
  EXPECT_GT(run.tracker_switches, 10);
  EXPECT_GT(late_min_error, scenario.tracking.rho_deadband_m);
  // The same with direction_from_travel: tracked without a switch.
  scenario.tracking.direction_from_travel = true;
  const RunRecord fixed = RunScenario(scenario);
  EXPECT_EQ(fixed.tracker_switches, 0);
  EXPECT_LT(PositionError(fixed.samples.back()), scenario.tracking.rho_deadband_m);
}

// The TrackingParams keys added with the direction and boundary-layer
// options are read from scenario files.
TEST(TrackingScenarios, NewTrackingKeysAreParsed) {
  const std::string text = R"(name: keys
kind: tracking
duration_s: 1.0
tracking: {direction_from_travel: false, min_travel_speed_mps: 0.2, boundary_layer: [0.02, 0.01]}
robots:
  - {id: 1, position_m: [0.0, 0.0], heading_rad: 0.0}
)";
  const Scenario s = io::ParseScenario(text, "keys");
  EXPECT_FALSE(s.tracking.direction_from_travel);
  EXPECT_DOUBLE_EQ(s.tracking.min_travel_speed_mps, 0.2);
  EXPECT_DOUBLE_EQ(s.tracking.boundary_layer.x(), 0.02);
  EXPECT_DOUBLE_EQ(s.tracking.boundary_layer.y(), 0.01);
  const Scenario d = io::ParseScenario(
      "name: d\nkind: tracking\nduration_s: 1.0\nrobots:\n  - {id: 1, position_m: [0, 0]}\n", "d");
  EXPECT_TRUE(d.tracking.direction_from_travel);
  EXPECT_DOUBLE_EQ(d.tracking.boundary_layer.norm(), 0.0);
  EXPECT_THROW(io::ParseScenario("name: n\nkind: tracking\nduration_s: 1.0\n"
                                 "tracking: {boundary_layer: [-0.1, 0.0]}\nrobots:\n"
                                 "  - {id: 1, position_m: [0, 0]}\n",
                                 "n"),
               io::ScenarioError);
}

}  // namespace
}  // namespace formation
