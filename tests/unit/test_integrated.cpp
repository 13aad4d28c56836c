// The integrated three-layer system of paper Section V: schedule, the
// waypoint reference, and the paper scenario end to end in one process.
#include <gtest/gtest.h>

#include <cmath>

#include "formation/metrics.hpp"
#include "formation/onboard.hpp"
#include "test_support.hpp"

namespace formation {
namespace {

TEST(Schedule, HoldThenBatchesOfResetGenerateCatchUp) {
  const IntegratedSchedule schedule;  // 20 s hold, 3 s batches, 1 s generation
  const ScheduleSteps steps = ToSteps(schedule, 0.01);
  EXPECT_EQ(LocateStep(steps, 0).phase, OnboardPhase::kHold);
  EXPECT_EQ(LocateStep(steps, 1999).phase, OnboardPhase::kHold);
  EXPECT_EQ(LocateStep(steps, 2000).phase, OnboardPhase::kReset);
  EXPECT_EQ(LocateStep(steps, 2001).phase, OnboardPhase::kGenerate);
  EXPECT_EQ(LocateStep(steps, 2100).phase, OnboardPhase::kGenerate);
  EXPECT_EQ(LocateStep(steps, 2101).phase, OnboardPhase::kCatchUp);
  EXPECT_EQ(LocateStep(steps, 2299).phase, OnboardPhase::kCatchUp);
  const SchedulePosition next = LocateStep(steps, 2300);
  EXPECT_EQ(next.phase, OnboardPhase::kReset);
  EXPECT_EQ(next.batch, 1);
  // 10 waypoints per batch: generation / waypoint period.
  EXPECT_EQ(steps.generation / steps.waypoint, 10);
}

TEST(WaypointReference, InterpolatesPositionsAndVelocitiesOfTheWaypoints) {
  OnboardState state;
  const double T = 0.1;
  // Waypoints on a parabola p(t) = (t, t^2), with exact velocities.
  for (int i = 0; i <= 10; ++i) {
    const double t = i * T;
    state.waypoints[i] = {Vec2(t, t * t), Vec2(1.0, 2.0 * t)};
  }
  state.waypoint_count = 11;
  for (int i = 0; i < 10; ++i) {
    const Reference at = WaypointReference(state, T, i * T, 0.0, 100.0);
    EXPECT_NEAR(at.x_m, i * T, 1e-12);
    EXPECT_NEAR(at.y_m, i * T * i * T, 1e-12);
    EXPECT_NEAR(at.xd_mps, 1.0, 1e-9);
    EXPECT_NEAR(at.yd_mps, 2.0 * i * T, 1e-9);
    // A cubic Hermite reproduces a quadratic exactly: acceleration (0, 2).
    const Reference mid = WaypointReference(state, T, (i + 0.5) * T, 0.0, 100.0);
    EXPECT_NEAR(mid.ydd_mps2, 2.0, 1e-6);
    EXPECT_NEAR(mid.xdd_mps2, 0.0, 1e-6);
    // Heading along the velocity, its rate (x'y'' - y'x'') / |v|^2.
    const double t = (i + 0.5) * T;
    EXPECT_NEAR(mid.theta_rad, std::atan2(2.0 * t, 1.0), 1e-9);
    EXPECT_NEAR(mid.thetad_radps, 2.0 / (1.0 + 4.0 * t * t), 1e-6);
  }
}

TEST(WaypointReference, TurnRateIsBoundedByTheRobotLimit) {
  OnboardState state;
  state.waypoints[0] = {Vec2(0, 0), Vec2(0.1, 0.0)};
  state.waypoints[1] = {Vec2(0.005, 0.005), Vec2(0.0, 0.1)};  // a sharp bend at a crawl
  state.waypoint_count = 2;
  for (double tau = 0.0; tau <= 0.1; tau += 0.01) {
    EXPECT_LE(std::abs(WaypointReference(state, 0.1, tau, 0.0, 4.5).thetad_radps), 4.5 + 1e-12);
  }
}

// Fuzz finding F2: a robot whose first sample falls inside a batch (late
// start, missed reset) holds still until the next reset instead of reading
// a waypoint it never generated; from that reset on it runs normally.
TEST(Onboard, FirstSampleInsideABatchHoldsUntilTheNextReset) {
  const Scenario s =
      io::LoadScenario(test::SourcePath("scenarios/integrated_alpha3_obstacle.yaml"));
  const OnboardModel model = s.Onboard();
  const ScheduleSteps steps = ToSteps(s.schedule, s.navigation.sample_time_s);
  const RobotSpec& r = s.robots[0];
  const RobotState pose{r.position_m.x(), r.position_m.y(), r.heading_rad, 0.0, 0.0};
  std::vector<PeerState> team;
  for (const RobotSpec& q : s.robots) team.push_back({q.id, q.position_m, Vec2::Zero()});
  OnboardState state = MakeOnboardState(pose, s.centre_initial);
  for (long long j : {steps.waypoint + 3, steps.generation + 5}) {  // generation, catch-up
    const long long step = steps.hold + j;
    ASSERT_NE(LocateStep(steps, step).phase, OnboardPhase::kReset);
    const OnboardOutput out = StepOnboard(model, r.id, state, {step, pose, team});
    EXPECT_EQ(state.waypoint_count, 0);
    EXPECT_EQ(state.agent.p_m, r.position_m) << "the agent must not move before a reset";
    EXPECT_TRUE(out.reference.stationary);
    EXPECT_TRUE(std::isfinite(out.tracking.torques.left_Nm));
  }
  const OnboardOutput reset =
      StepOnboard(model, r.id, state, {steps.hold + steps.batch, pose, team});
  EXPECT_TRUE(reset.batch_started);
  EXPECT_EQ(state.waypoint_count, 1);
}

/// Runs an integrated scenario, checking properties at every sample.
struct IntegratedRun {
  RobotTeamState end;
  RunMetrics formation;
  double min_robot_clearance_m = 1e9;
  double max_speed_mps = 0, max_turn_rate_radps = 0;
  double worst_batch_end_excess_m = -1e9;  ///< batch-end error minus its deadband bound
  double max_hold_end_heading_error_rad = 0;
  int batch_end_samples = 0;  ///< robot samples the batch-end check looked at
  int hold_end_samples = 0;   ///< robot samples the hold-end check looked at
};

IntegratedRun RunIntegrated(const Scenario& s) {
  IntegratedRun run;
  const OnboardModel onboard = s.Onboard();
  const ScheduleSteps steps = ToSteps(s.schedule, s.navigation.sample_time_s);
  RobotTeamState state = MakeRobotTeamState(s);
  std::vector<TeamEvent> events;
  std::vector<MemberSample> samples;
  std::vector<PeerState> team;
  while (state.step < s.StepCount()) {
    const long long k = state.step;
    StepRobotTeam(s, onboard, state, events, samples);
    team.clear();
    const SchedulePosition next = LocateStep(steps, k + 1);
    for (const MemberSample& m : samples) {
      team.push_back(m.nav);
      const Vec2 p(m.pose.x_m, m.pose.y_m);
      for (const Obstacle& o : s.navigation.obstacles) {
        run.min_robot_clearance_m =
            std::min(run.min_robot_clearance_m, DistanceToBoundary(o, p).distance_m);
      }
      run.max_speed_mps = std::max(run.max_speed_mps, std::abs(m.pose.v_mps));
      run.max_turn_rate_radps = std::max(run.max_turn_rate_radps, std::abs(m.pose.omega_radps));
      const Vec2 ref(m.out.reference.x_m, m.out.reference.y_m);
      if (next.phase == OnboardPhase::kReset && next.batch >= 2) {
        // At the end of a batch the reference has stood still for ~2 s. The
        // tracker's deadbands accept |rho_e| < 0.05 m and |phi_e| < 0.005
        // rad, i.e. a position error of up to 0.05 + rho * 0.005 (rho about
        // the polar origin); allow one more radial deadband for the robot's
        // stopping distance. The first batch (start from rest) is excluded.
        const double rho = (p - s.tracking.origin_m).norm();
        const double bound = 2.0 * s.tracking.rho_deadband_m + rho * s.tracking.phi_deadband_rad;
        run.worst_batch_end_excess_m =
            std::max(run.worst_batch_end_excess_m, (p - ref).norm() - bound);
        ++run.batch_end_samples;
      }
      if (k + 1 == steps.hold) {
        ++run.hold_end_samples;
        run.max_hold_end_heading_error_rad =
            std::max(run.max_hold_end_heading_error_rad, std::abs(m.out.tracking.theta_e_rad));
      }
    }
    run.formation.Add(s.navigation, k * s.navigation.sample_time_s, team, samples.front().centre_m);
  }
  run.end = state;
  return run;
}

TEST(Integrated, PaperScenarioMeetsItsBoundsEndToEnd) {
  const Scenario s =
      io::LoadScenario(test::SourcePath("scenarios/integrated_alpha3_obstacle.yaml"));
  const IntegratedRun run = RunIntegrated(s);
  // Both checks below ran, as often as the schedule implies: the hold ends
  // once, and batches 2, 3, ... start at hold + b * batch within the run
  // (the first batch, from rest, is not checked), each for every robot.
  const int robots = static_cast<int>(s.robots.size());
  const int last_batch =  // index of the last batch that starts within the run
      static_cast<int>(std::floor((s.duration_s - s.schedule.hold_s) / s.schedule.batch_s + 1e-9));
  ASSERT_GE(last_batch, 2);
  EXPECT_EQ(run.hold_end_samples, robots);
  EXPECT_EQ(run.batch_end_samples, robots * (last_batch - 1));
  // The hold aligns every robot's heading with its first navigation segment.
  EXPECT_LT(run.max_hold_end_heading_error_rad, 0.05);
  // Batch ends: every robot has caught up with its last waypoint to within
  // what the tracker's deadbands allow. This holds for the stop-and-go
  // batches only (the reference stands still for the last 2 s); with the
  // continuous join the reference never stops, and test_actuators.cpp
  // checks that pipeline's join instead.
  if (s.schedule.join == BatchJoin::kPaper) {
    EXPECT_LE(run.worst_batch_end_excess_m, 0.0);
  }
  // The real robots never enter the obstacle and respect their limits.
  EXPECT_GT(run.min_robot_clearance_m, 0.0);
  EXPECT_LE(run.max_speed_mps, s.robot.max_speed_mps + 1e-12);
  EXPECT_LE(run.max_turn_rate_radps, s.robot.max_turn_rate_radps + 1e-12);
  // The navigation layer ends in the regular polygon of the predicted radius
  // (5 % of r*, 10 degrees: the convergence tolerance of the metrics).
  const FormationShape& shape = run.formation.last_shape();
  EXPECT_LE(shape.max_radius_error_m, 0.05 * shape.predicted_radius_m);
  EXPECT_LE(shape.max_gap_error_rad, 10.0 * M_PI / 180.0);
  // And the team went past the obstacle.
  EXPECT_GT(run.end.members.front().onboard.centre.p_m.y(), s.navigation.obstacles[0].centre_m.y());
}

TEST(Integrated, MalfunctionLeavesAnNMinusOneGon) {
  Scenario s = io::LoadScenario(test::SourcePath("scenarios/integrated_alpha3_malfunction.yaml"));
  const IntegratedRun run = RunIntegrated(s);
  int active = 0;
  for (const RobotMember& m : run.end.members) active += m.active;
  EXPECT_EQ(active, static_cast<int>(s.robots.size()) - 1);
  const FormationShape& shape = run.formation.last_shape();
  EXPECT_EQ(run.formation.last_team_size(), active);
  EXPECT_LE(shape.max_radius_error_m, 0.05 * shape.predicted_radius_m);
  EXPECT_LE(shape.max_gap_error_rad, 10.0 * M_PI / 180.0);
}

}  // namespace
}  // namespace formation
