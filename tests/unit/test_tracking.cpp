// Sliding-mode tracking in polar coordinates (Eqs. 11-14,
// docs/tracking.md#4-position-modes-eqs-12-13 on): the closed loop obeys s' = -Q s - P sgn(s) in
// every mode, and the tracker converges. Bounds come from the reaching law and the step size, not
// from recorded runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include "formation/robot_dynamics.hpp"
#include "formation/tracking.hpp"
#include "test_support.hpp"

namespace formation {
namespace {

using test::kPi;

double Sgn(double x) {
  return static_cast<double>((x > 0.0) - (x < 0.0));
}

// Reference on the line y = 0 at speed v, heading 0.
Reference LineReference(double t_s, double v_mps) {
  RobotState pose;
  pose.x_m = v_mps * t_s;
  pose.v_mps = v_mps;
  return UnicycleReference(pose, 0.0, 0.0);
}

// Reference on the circle of radius R about (0, 0), counter-clockwise at speed v.
Reference CircleReference(double t_s, double radius_m, double v_mps) {
  const double w = v_mps / radius_m;
  RobotState pose;
  pose.x_m = radius_m * std::cos(w * t_s);
  pose.y_m = radius_m * std::sin(w * t_s);
  pose.theta_rad = w * t_s + 0.5 * kPi;
  pose.v_mps = v_mps;
  pose.omega_radps = w;
  return UnicycleReference(pose, 0.0, 0.0);
}

RobotState PoseNear(const Reference& ref, double dx_m, double dy_m, double dtheta_rad) {
  RobotState r;
  r.x_m = ref.x_m + dx_m;
  r.y_m = ref.y_m + dy_m;
  r.theta_rad = ref.theta_rad + dtheta_rad;
  return r;
}

using ReferenceFn = std::function<Reference(double)>;
using Observer = std::function<bool(double, const RobotState&, const TrackingOutput&)>;

// Closed loop: tracker sampled every dt_s, torques held, robot integrated
// with `substeps`. The observer returns false to stop.
RobotState RunClosedLoop(const TrackingParams& tp, const RobotParams& rp, RobotState robot,
                         const ReferenceFn& reference, double dt_s, int substeps, double duration_s,
                         const Observer& observe, const DisturbanceParams& disturbance = {},
                         TrackerState* tracker_out = nullptr) {
  TrackerState tracker;
  const int n = static_cast<int>(duration_s / dt_s + 0.5);
  for (int k = 0; k <= n; ++k) {
    const double t = k * dt_s;
    const TrackingOutput out = ComputeTracking(tp, rp, robot, reference(t), tracker);
    if (!observe(t, robot, out)) break;
    robot = StepRobot(rp, robot, out.torques, DisturbanceTorque(disturbance, t, 1), dt_s, substeps);
  }
  if (tracker_out != nullptr) *tracker_out = tracker;
  return robot;
}

// ---------------------------------------------------------------------------
// Polar quantities
// ---------------------------------------------------------------------------

TEST(TrackingPolar, WrapToPiRange) {
  EXPECT_DOUBLE_EQ(WrapToPi(kPi), kPi);
  EXPECT_DOUBLE_EQ(WrapToPi(-kPi), kPi);
  EXPECT_NEAR(WrapToPi(3.0 * kPi), kPi, 1e-12);
  EXPECT_NEAR(WrapToPi(2.0 * kPi + 0.3), 0.3, 1e-12);
  EXPECT_NEAR(WrapToPi(-2.0 * kPi - 0.3), -0.3, 1e-12);
  for (double a = -20.0; a < 20.0; a += 0.37) {
    const double w = WrapToPi(a);
    ASSERT_GT(w, -kPi);
    ASSERT_LE(w, kPi);
    ASSERT_NEAR(std::remainder(w - a, 2.0 * kPi), 0.0, 1e-12);
  }
}

TEST(TrackingPolar, DesiredPolarOnACircleAboutTheOrigin) {
  TrackingParams tp;
  tp.origin_m = Vec2(0.0, 0.0);
  const double radius = 3.0;
  const double v = 1.5;
  const Reference ref = CircleReference(2.0, radius, v);
  const PolarTrajectory d = DesiredPolar(tp, ref);
  EXPECT_NEAR(d.q.x(), radius, 1e-12);
  EXPECT_NEAR(d.q.y(), WrapToPi(2.0 * v / radius), 1e-12);
  EXPECT_NEAR(d.q_dot.x(), 0.0, 1e-12);
  EXPECT_NEAR(d.q_dot.y(), v / radius, 1e-12);
  EXPECT_NEAR(d.q_ddot.x(), 0.0, 1e-12);
  EXPECT_NEAR(d.q_ddot.y(), 0.0, 1e-12);
  EXPECT_NEAR(d.q_dot.z(), v / radius, 1e-12);
}

TEST(TrackingPolar, DesiredPolarDerivativesAreConsistent) {
  // A generic smooth curve about an off-centre origin: the analytic first
  // and second derivatives match central differences of the analytic values.
  TrackingParams tp;
  tp.origin_m = Vec2(-1.0, 2.0);
  auto ref_at = [](double t) {
    Reference r;
    r.x_m = 2.0 + std::sin(t);
    r.y_m = 1.0 + 0.5 * t * t;
    r.xd_mps = std::cos(t);
    r.yd_mps = t;
    r.xdd_mps2 = -std::sin(t);
    r.ydd_mps2 = 1.0;
    r.theta_rad = 0.3 * t * t;
    r.thetad_radps = 0.6 * t;
    r.thetadd_radps2 = 0.6;
    return r;
  };
  const double h = 1e-5;
  for (double t : {0.3, 1.1, 2.7}) {
    const PolarTrajectory d = DesiredPolar(tp, ref_at(t));
    const PolarTrajectory plus = DesiredPolar(tp, ref_at(t + h));
    const PolarTrajectory minus = DesiredPolar(tp, ref_at(t - h));
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(d.q_dot[i], (plus.q[i] - minus.q[i]) / (2.0 * h), 1e-7) << "t=" << t;
      EXPECT_NEAR(d.q_ddot[i], (plus.q_dot[i] - minus.q_dot[i]) / (2.0 * h), 1e-7) << "t=" << t;
    }
  }
}

// ---------------------------------------------------------------------------
// Sliding variables
// ---------------------------------------------------------------------------

TEST(TrackingSurface, VanishesOnTheReferenceForward) {
  TrackingParams tp;
  tp.origin_m = Vec2(0.0, -5.0);
  RobotState pose;
  pose.x_m = 1.0;
  pose.y_m = 0.5;
  pose.theta_rad = 0.8;
  pose.v_mps = 1.2;
  pose.omega_radps = -0.4;
  const Reference ref = UnicycleReference(pose, 0.3, 0.1);
  const Eigen::Vector2d s = SlidingVariables(tp, pose, ref, TrackingMode::kForward);
  EXPECT_NEAR(s.norm(), 0.0, 1e-12);
}

TEST(TrackingSurface, VanishesOnTheReversedReference) {
  // Reverse mode: the robot drives backwards along the reference, heading
  // theta_d + pi, v = -v_d. Its heading error is measured from theta_d + pi.
  TrackingParams tp;
  tp.origin_m = Vec2(0.0, -5.0);
  RobotState pose;
  pose.x_m = 1.0;
  pose.y_m = 0.5;
  pose.theta_rad = 0.8;
  pose.v_mps = 1.2;
  pose.omega_radps = -0.4;
  const Reference ref = UnicycleReference(pose, 0.0, 0.0);
  RobotState robot = pose;
  robot.theta_rad = pose.theta_rad + kPi;
  robot.v_mps = -pose.v_mps;
  const Eigen::Vector2d s = SlidingVariables(tp, robot, ref, TrackingMode::kReverse);
  EXPECT_NEAR(s.norm(), 0.0, 1e-12);
  // The forward surface differs there only by its k3 theta_e term, with
  // theta_e = pi measured from theta_d: s = M (0, 0, k3 pi) = (0, k3 pi).
  const Eigen::Vector2d s_fwd = SlidingVariables(tp, robot, ref, TrackingMode::kForward);
  EXPECT_NEAR(s_fwd.x(), 0.0, 1e-12);
  EXPECT_NEAR(std::abs(s_fwd.y()), tp.k3_position_per_s * kPi, 1e-9);
}

TEST(TrackingSurface, VanishesOnAReversingReference) {
  // A reference driving backwards (v_d < 0 along theta_d): its direction of
  // travel is theta_d + pi. A robot on it backs with it (reverse mode,
  // heading theta_d); a robot facing its direction of travel drives forwards
  // (forward mode, heading theta_d + pi). s = 0 exactly on both.
  TrackingParams tp;
  tp.origin_m = Vec2(0.0, -5.0);
  RobotState pose;
  pose.x_m = 1.0;
  pose.y_m = 0.5;
  pose.theta_rad = 0.8;
  pose.v_mps = -1.2;
  pose.omega_radps = -0.4;
  const Reference ref = UnicycleReference(pose, 0.3, 0.1);
  ASSERT_TRUE(ReferenceDrivesBackwards(tp, ref));
  EXPECT_NEAR(WrapToPi(TravelHeading(tp, ref) - pose.theta_rad - kPi), 0.0, 1e-12);
  EXPECT_NEAR(SlidingVariables(tp, pose, ref, TrackingMode::kReverse).norm(), 0.0, 1e-12);
  RobotState facing = pose;
  facing.theta_rad = pose.theta_rad + kPi;
  facing.v_mps = -pose.v_mps;
  EXPECT_NEAR(SlidingVariables(tp, facing, ref, TrackingMode::kForward).norm(), 0.0, 1e-12);
  // The printed rule measures the heading from theta_d (+ pi in reverse):
  // the same states are then off the surface by k3 pi in s_2.
  tp.direction_from_travel = false;
  EXPECT_NEAR(std::abs(SlidingVariables(tp, pose, ref, TrackingMode::kReverse).y()),
              tp.k3_position_per_s * kPi, 1e-9);
}

TEST(TrackingSurface, TorquesRealiseTheCommandedAcceleration) {
  const TrackingParams tp;
  const RobotParams rp;
  TrackerState ts;
  RobotState robot;
  robot.x_m = 3.0;
  robot.y_m = 1.0;
  const TrackingOutput out = ComputeTracking(tp, rp, robot, LineReference(0.0, 1.0), ts);
  const Eigen::Vector2d a = Accelerations(rp, out.torques);
  EXPECT_NEAR(a.x(), out.z_dot_cmd.x(), 1e-9);
  EXPECT_NEAR(a.y(), out.z_dot_cmd.y(), 1e-9);
  // The coupling guard keeps A invertible with the paper's k0.
  EXPECT_GE(std::abs(out.coupling), tp.min_coupling - 1e-12);
}

TEST(TrackingSurface, CouplingStaysAwayFromZeroAlongARun) {
  TrackingParams tp;
  tp.origin_m = Vec2(-5.0, -5.0);
  const RobotParams rp;
  const Reference point = StationaryReference(0.0, 0.0, 0.0);
  double min_coupling = 1e9;
  int limited = 0;
  RunClosedLoop(
      tp, rp, PoseNear(point, 1.0, 1.0, 0.0), [&](double) { return point; }, 0.01, 10, 5.0,
      [&](double, const RobotState&, const TrackingOutput& out) {
        min_coupling = std::min(min_coupling, std::abs(out.coupling));
        EXPECT_FALSE(out.coupling_damped);
        EXPECT_LE(out.k0, tp.k0);
        if (out.k0_limited) ++limited;
        return true;
      });
  EXPECT_GE(min_coupling, tp.min_coupling - 1e-12);
  EXPECT_GT(limited, 0);  // the run exercised the limit
}

TEST(TrackingSurface, PrintedK0LeavesNoSlidingSolution) {
  // docs/tracking.md section 5. s_2 does not depend on v, and depends on
  // omega only through s_theta: s_2 = Lat + s_theta + k0 a2 |s_theta|. At a
  // pose with sgn(rho_e) = sgn(phi_e) = 1 and phi - theta = pi/4, a2 = sqrt 2,
  // so k0 a2 > 1 for the paper's k0 and s_2 >= Lat > 0 for every omega: the
  // manifold s = 0 does not exist there, for any omega. limit_k0 makes s_2
  // strictly monotone in omega (slopes >= min_coupling), so a root exists
  // (here beyond the turn-rate limit: the robot turns at full rate).
  TrackingParams tp;
  tp.origin_m = Vec2(0.0, 0.0);
  const Reference point = StationaryReference(5.0, 0.0, 0.0);
  const double rho = 6.0;
  const double phi = 0.1;
  RobotState robot;
  robot.x_m = rho * std::cos(phi);
  robot.y_m = rho * std::sin(phi);
  robot.theta_rad = phi - 0.25 * kPi;
  auto s2_range = [&](const TrackingParams& params) {
    double lo = 1e9;
    double hi = -1e9;
    for (double w = -50.0; w <= 50.0; w += 1e-2) {
      RobotState r = robot;
      r.omega_radps = w;
      const double s2 = SlidingVariables(params, r, point, TrackingMode::kForward).y();
      lo = std::min(lo, s2);
      hi = std::max(hi, s2);
    }
    return std::pair<double, double>(lo, hi);
  };
  TrackingParams printed = tp;
  printed.limit_k0 = false;
  ASSERT_GT(printed.k0 * std::sqrt(2.0), 1.0);
  EXPECT_GT(s2_range(printed).first, 0.0);
  const auto limited = s2_range(tp);
  EXPECT_LT(limited.first, 0.0);
  EXPECT_GT(limited.second, 0.0);
}

// ---------------------------------------------------------------------------
// Mode logic
// ---------------------------------------------------------------------------

TEST(TrackingModes, PaperRule) {
  TrackingParams tp;
  tp.origin_m = Vec2(-5.0, -5.0);
  const TrackerState fresh;
  const Reference point = StationaryReference(0.0, 0.0, 0.0);
  // On the target, stationary: heading mode, whatever the heading error.
  EXPECT_EQ(SelectMode(tp, PoseNear(point, 0.0, 0.0, 3.0), point, fresh), TrackingMode::kHeading);
  EXPECT_EQ(SelectMode(tp, PoseNear(point, 0.0, 0.0, 0.2), point, fresh), TrackingMode::kHeading);
  // Moving reference at the same pose: position modes, chosen by cos(theta_e).
  Reference moving = point;
  moving.stationary = false;
  EXPECT_EQ(SelectMode(tp, PoseNear(moving, 0.0, 0.0, 0.2), moving, fresh), TrackingMode::kForward);
  EXPECT_EQ(SelectMode(tp, PoseNear(moving, 0.0, 0.0, 3.0), moving, fresh), TrackingMode::kReverse);
  EXPECT_EQ(SelectMode(tp, PoseNear(moving, 0.0, 0.0, -1.6), moving, fresh),
            TrackingMode::kReverse);
  EXPECT_EQ(SelectMode(tp, PoseNear(moving, 0.0, 0.0, -1.5), moving, fresh),
            TrackingMode::kForward);
  // Outside either deadband: position mode. Radial offset beyond rho_deadband:
  const double out_rho = 1.2 * tp.rho_deadband_m / std::sqrt(2.0);
  EXPECT_EQ(SelectMode(tp, PoseNear(point, out_rho, out_rho, 0.2), point, fresh),
            TrackingMode::kForward);
  // Tangential offset along (-1, 1)/sqrt 2 of length delta: phi_e = delta/rho,
  // rho = 5 sqrt 2; components delta/sqrt 2 = phi_e * 5.
  const double beyond = 1.2 * tp.phi_deadband_rad * 5.0;
  EXPECT_EQ(SelectMode(tp, PoseNear(point, -beyond, beyond, 3.0), point, fresh),
            TrackingMode::kReverse);
  // ... and just inside both.
  const double inside = 0.5 * tp.phi_deadband_rad * 5.0;
  EXPECT_EQ(SelectMode(tp, PoseNear(point, -inside, inside, 3.0), point, fresh),
            TrackingMode::kHeading);
}

TEST(TrackingModes, DirectionIsLatchedForAStationaryReference) {
  TrackingParams tp;
  tp.origin_m = Vec2(-5.0, -5.0);
  const Reference point = StationaryReference(0.0, 0.0, 0.0);
  const RobotState backwards = PoseNear(point, 1.0, 1.0, 2.5);  // cos(theta_e) < 0
  TrackerState forward;
  forward.initialised = true;
  forward.mode = TrackingMode::kForward;
  EXPECT_EQ(SelectMode(tp, backwards, point, forward), TrackingMode::kForward);
  tp.latch_direction_when_stationary = false;
  EXPECT_EQ(SelectMode(tp, backwards, point, forward), TrackingMode::kReverse);
}

TEST(TrackingModes, HysteresisDelaysTheDirectionSwitch) {
  TrackingParams tp;
  tp.origin_m = Vec2(0.0, -5.0);
  tp.direction_hysteresis = 0.2;
  const Reference moving = LineReference(0.0, 1.0);
  TrackerState forward;
  forward.initialised = true;
  forward.mode = TrackingMode::kForward;
  TrackerState reverse = forward;
  reverse.mode = TrackingMode::kReverse;
  const RobotState slightly_back = PoseNear(moving, 0.5, 0.5, 0.5 * kPi + 0.1);
  EXPECT_EQ(SelectMode(tp, slightly_back, moving, forward), TrackingMode::kForward);
  EXPECT_EQ(SelectMode(tp, slightly_back, moving, reverse), TrackingMode::kReverse);
  const RobotState clearly_back = PoseNear(moving, 0.5, 0.5, 0.5 * kPi + 0.3);
  EXPECT_EQ(SelectMode(tp, clearly_back, moving, forward), TrackingMode::kReverse);
}

TEST(TrackingModes, DirectionFromTravelForAReversingReference) {
  // Reverse iff the robot faces away from the direction of travel. For a
  // reference driving forwards that is the paper's cos(theta_e) < 0; for one
  // driving backwards the rule is mirrored.
  TrackingParams tp;
  tp.origin_m = Vec2(0.0, -5.0);
  const TrackerState fresh;
  const Reference backwards = LineReference(0.0, -1.0);  // heading 0, v_d = -1
  ASSERT_LT(ReferenceSpeed(backwards), 0.0);
  const RobotState along = PoseNear(backwards, 0.3, 0.3, 0.2);         // faces theta_d
  const RobotState facing = PoseNear(backwards, 0.3, 0.3, kPi - 0.2);  // faces the travel
  EXPECT_EQ(SelectMode(tp, along, backwards, fresh), TrackingMode::kReverse);
  EXPECT_EQ(SelectMode(tp, facing, backwards, fresh), TrackingMode::kForward);
  // Hysteresis acts on the same cosine.
  tp.direction_hysteresis = 0.2;
  TrackerState forward;
  forward.initialised = true;
  forward.mode = TrackingMode::kForward;
  const RobotState slightly_along = PoseNear(backwards, 0.3, 0.3, 0.5 * kPi - 0.1);
  EXPECT_EQ(SelectMode(tp, slightly_along, backwards, forward), TrackingMode::kForward);
  EXPECT_EQ(SelectMode(tp, PoseNear(backwards, 0.3, 0.3, 0.5 * kPi - 0.3), backwards, forward),
            TrackingMode::kReverse);
  tp.direction_hysteresis = 0.0;
  // Slower than min_travel_speed: the direction of travel is theta_d.
  const Reference crawl = LineReference(0.0, -0.5 * tp.min_travel_speed_mps);
  EXPECT_FALSE(ReferenceDrivesBackwards(tp, crawl));
  EXPECT_EQ(SelectMode(tp, along, crawl, fresh), TrackingMode::kForward);
  // The printed rule.
  tp.direction_from_travel = false;
  EXPECT_EQ(SelectMode(tp, along, backwards, fresh), TrackingMode::kForward);
  EXPECT_EQ(SelectMode(tp, facing, backwards, fresh), TrackingMode::kReverse);
}

TEST(TrackingModes, SwitchesAreCounted) {
  const TrackingParams tp;
  const RobotParams rp;
  TrackerState ts;
  const Reference moving = LineReference(0.0, 1.0);
  ComputeTracking(tp, rp, PoseNear(moving, 0.5, 3.0, 0.0), moving, ts);
  EXPECT_EQ(ts.mode_switches, 0);
  ComputeTracking(tp, rp, PoseNear(moving, 0.5, 3.0, 3.0), moving, ts);
  EXPECT_EQ(ts.mode, TrackingMode::kReverse);
  EXPECT_EQ(ts.mode_switches, 1);
}

// ---------------------------------------------------------------------------
// Reaching law s' = -Q s - P sgn(s), each mode, simulated closed loop
// ---------------------------------------------------------------------------

// Checks each component of s along the closed loop against the solution of
// s_i' = -q_i s_i - p_i sgn(s_i) from s_i(0):
//   |s_i(t)| = (|s_i(0)| + p_i/q_i) e^{-q_i t} - p_i/q_i  until it reaches 0
//   at T_i = ln(1 + q_i |s_i(0)| / p_i) / q_i, and |s_i| stays O(dt) after.
// The window ends when the surface itself changes (mode, sgn(rho_e),
// sgn(phi_e)); it must cover both reaching phases.
void ExpectReachingLaw(const TrackingParams& tp, const RobotState& robot0,
                       const ReferenceFn& reference, TrackingMode expected_mode,
                       double duration_s) {
  const RobotParams rp;
  const double dt = 0.001;
  Eigen::Vector2d s0 = Eigen::Vector2d::Zero();
  Eigen::Vector2d reach_time = Eigen::Vector2d::Zero();
  double t_first_reach[2] = {-1.0, -1.0};
  double max_after[2] = {0.0, 0.0};
  double max_envelope_error[2] = {0.0, 0.0};
  double sg_rho = 0.0;
  double sg_phi = 0.0;
  double window_end = duration_s;
  bool saturated = false;
  RunClosedLoop(tp, rp, robot0, reference, dt, 2, duration_s,
                [&](double t, const RobotState& r, const TrackingOutput& out) {
                  if (t == 0.0) {
                    s0 = out.s;
                    sg_rho = Sgn(out.rho_e_m);
                    sg_phi = Sgn(out.phi_e_rad);
                    for (int i = 0; i < 2; ++i) {
                      const double q = tp.q_diag[i];
                      const double p = tp.p_diag[i];
                      reach_time[i] = std::log(1.0 + q * std::abs(s0[i]) / p) / q;
                    }
                    EXPECT_EQ(out.mode, expected_mode);
                  }
                  const bool surface_changed =
                      out.mode != expected_mode ||
                      (expected_mode != TrackingMode::kHeading &&
                       (Sgn(out.rho_e_m) != sg_rho || Sgn(out.phi_e_rad) != sg_phi));
                  if (surface_changed) {
                    window_end = t;
                    return false;
                  }
                  saturated = saturated || std::abs(r.v_mps) >= rp.max_speed_mps ||
                              std::abs(r.omega_radps) >= rp.max_turn_rate_radps;
                  for (int i = 0; i < 2; ++i) {
                    const double q = tp.q_diag[i];
                    const double p = tp.p_diag[i];
                    if (t_first_reach[i] < 0.0 &&
                        (std::abs(out.s[i]) <= p * dt || Sgn(out.s[i]) != Sgn(s0[i]))) {
                      t_first_reach[i] = t;
                    }
                    if (t_first_reach[i] >= 0.0) {
                      max_after[i] = std::max(max_after[i], std::abs(out.s[i]));
                    } else {
                      const double predicted = (std::abs(s0[i]) + p / q) * std::exp(-q * t) - p / q;
                      max_envelope_error[i] =
                          std::max(max_envelope_error[i], std::abs(std::abs(out.s[i]) - predicted));
                    }
                  }
                  return true;
                });
  ASSERT_FALSE(saturated) << "the scenario must not saturate v or omega";
  ASSERT_GT(window_end, reach_time.maxCoeff() + 0.1) << "window too short for the check";
  for (int i = 0; i < 2; ++i) {
    const double q = tp.q_diag[i];
    const double p = tp.p_diag[i];
    SCOPED_TRACE(testing::Message() << "component " << i << ", s(0) = " << s0[i]);
    // Away from 0 the decay follows the law; the error is the O(q dt) of
    // holding the torque over a sample.
    EXPECT_LT(max_envelope_error[i], 2.0 * q * dt * std::abs(s0[i]) + 3.0 * p * dt);
    // Reaching time: within a few samples of T_i (not slower, not faster).
    ASSERT_GE(t_first_reach[i], 0.0);
    EXPECT_NEAR(t_first_reach[i], reach_time[i], 5.0 * dt + 2.0 * q * dt * reach_time[i]);
    // Chattering after reaching: bounded by the sample time.
    EXPECT_LT(max_after[i], 10.0 * p * dt);
  }
}

TEST(TrackingReachingLaw, ForwardMode) {
  TrackingParams tp;
  tp.origin_m = Vec2(0.0, -5.0);
  const auto ref = [](double t) { return LineReference(t, 1.0); };
  ExpectReachingLaw(tp, PoseNear(ref(0.0), -0.3, 0.4, -0.3), ref, TrackingMode::kForward, 0.8);
}

TEST(TrackingReachingLaw, ReverseMode) {
  TrackingParams tp;
  tp.origin_m = Vec2(0.0, -5.0);
  const auto ref = [](double t) { return LineReference(t, 1.0); };
  ExpectReachingLaw(tp, PoseNear(ref(0.0), -0.3, -0.4, kPi + 0.25), ref, TrackingMode::kReverse,
                    0.7);
}

TEST(TrackingReachingLaw, HeadingMode) {
  TrackingParams tp;
  tp.origin_m = Vec2(-5.0, -5.0);
  const Reference point = StationaryReference(0.0, 0.0, 0.0);
  RobotState robot = PoseNear(point, 0.0, 0.0, -2.5);
  robot.v_mps = 0.1;  // exercises s_1 = v - v_d
  robot.omega_radps = 0.5;
  ExpectReachingLaw(
      tp, robot, [&](double) { return point; }, TrackingMode::kHeading, 1.0);
}

TEST(TrackingReachingLaw, ForwardModeOnACircle) {
  TrackingParams tp;
  tp.origin_m = Vec2(0.0, 0.0);
  const auto ref = [](double t) { return CircleReference(t, 3.0, 1.0); };
  ExpectReachingLaw(tp, PoseNear(ref(0.0), 0.3, -0.4, 0.4), ref, TrackingMode::kForward, 0.8);
}

// ---------------------------------------------------------------------------
// Convergence
// ---------------------------------------------------------------------------

struct PointResult {
  TrackingMode first_mode = TrackingMode::kForward;
  TrackingMode last_mode = TrackingMode::kForward;
  double last_theta_e = 0.0;
  double last_rho_e = 0.0;
  double last_phi_e = 0.0;
  double max_speed = 0.0;
  double max_turn = 0.0;
};

PointResult RunPoint(const TrackingParams& tp, const Reference& point, const RobotState& robot0,
                     double duration_s) {
  const RobotParams rp;
  PointResult res;
  RunClosedLoop(
      tp, rp, robot0, [&](double) { return point; }, 0.01, 10, duration_s,
      [&](double t, const RobotState& r, const TrackingOutput& out) {
        if (t == 0.0) res.first_mode = out.mode;
        res.last_mode = out.mode;
        res.last_theta_e = out.theta_e_rad;
        res.last_rho_e = out.rho_e_m;
        res.last_phi_e = out.phi_e_rad;
        res.max_speed = std::max(res.max_speed, std::abs(r.v_mps));
        res.max_turn = std::max(res.max_turn, std::abs(r.omega_radps));
        return true;
      });
  return res;
}

void ExpectPointConvergence(double start_heading_offset, TrackingMode expected_first) {
  TrackingParams tp;
  tp.origin_m = Vec2(-5.0, -5.0);  // keeps rho near 7 m, away from the singularity
  const RobotParams rp;
  const Reference point = StationaryReference(0.0, 0.0, 0.0);
  for (const Vec2& offset : {Vec2(1, 1), Vec2(-1, 1), Vec2(-1, -1), Vec2(1, -1)}) {
    SCOPED_TRACE(testing::Message() << "offset " << offset.transpose());
    const PointResult res =
        RunPoint(tp, point, PoseNear(point, offset.x(), offset.y(), start_heading_offset), 15.0);
    EXPECT_EQ(res.first_mode, expected_first);
    EXPECT_EQ(res.last_mode, TrackingMode::kHeading);
    EXPECT_LT(std::abs(res.last_rho_e), tp.rho_deadband_m);
    EXPECT_LT(std::abs(res.last_phi_e), tp.phi_deadband_rad);
    EXPECT_LT(std::abs(res.last_theta_e), tp.phi_deadband_rad);
    EXPECT_LE(res.max_speed, rp.max_speed_mps);
    EXPECT_LE(res.max_turn, rp.max_turn_rate_radps);
  }
}

TEST(TrackingConvergence, ForwardPointFromFourQuadrants) {
  ExpectPointConvergence(0.0, TrackingMode::kForward);
}

TEST(TrackingConvergence, ReversePointFromFourQuadrants) {
  ExpectPointConvergence(kPi - 0.1, TrackingMode::kReverse);
}

// reference_backwards: the reference drives backwards, so the robot's
// heading settles at theta_d in reverse and at theta_d + pi forwards.
void ExpectMovingConvergence(const TrackingParams& tp, const ReferenceFn& reference,
                             double heading_offset, bool reverse,
                             bool reference_backwards = false) {
  const RobotParams rp;
  for (const Vec2& offset : {Vec2(0.5, 0.5), Vec2(-0.5, 0.5), Vec2(-0.5, -0.5), Vec2(0.5, -0.5)}) {
    SCOPED_TRACE(testing::Message()
                 << "offset " << offset.transpose() << " heading offset " << heading_offset);
    const double duration = 10.0;
    double late_max_position_error = 0.0;
    double late_max_heading_error = 0.0;
    double late_min_signed_speed = 1e9;
    TrackerState tracker;
    RunClosedLoop(
        tp, rp, PoseNear(reference(0.0), offset.x(), offset.y(), heading_offset), reference, 0.01,
        10, duration,
        [&](double t, const RobotState& r, const TrackingOutput& out) {
          if (t == 0.0) {
            EXPECT_EQ(out.mode, reverse ? TrackingMode::kReverse : TrackingMode::kForward);
          }
          if (t < duration / 2.0) return true;
          const Reference ref = reference(t);
          late_max_position_error =
              std::max(late_max_position_error, std::hypot(r.x_m - ref.x_m, r.y_m - ref.y_m));
          // Reverse: theta_e settles near pi (the robot backs along the path);
          // mirrored for a reference that drives backwards.
          const double settled = reverse != reference_backwards ? kPi : 0.0;
          const double heading_error = WrapToPi(out.theta_e_rad - settled);
          late_max_heading_error = std::max(late_max_heading_error, std::abs(heading_error));
          late_min_signed_speed = std::min(late_min_signed_speed, reverse ? -r.v_mps : r.v_mps);
          return true;
        },
        {}, &tracker);
    EXPECT_LT(late_max_position_error, 0.2 * tp.rho_deadband_m);
    EXPECT_LT(late_max_heading_error, 0.05);
    EXPECT_GT(late_min_signed_speed, 0.0);
    EXPECT_EQ(tracker.mode_switches, 0);
  }
}

TEST(TrackingConvergence, MovingLineForward) {
  TrackingParams tp;
  tp.origin_m = Vec2(0.0, -5.0);
  ExpectMovingConvergence(
      tp, [](double t) { return LineReference(t, 1.0); }, 0.2, false);
}

TEST(TrackingConvergence, MovingLineReverse) {
  TrackingParams tp;
  tp.origin_m = Vec2(0.0, -5.0);
  ExpectMovingConvergence(
      tp, [](double t) { return LineReference(t, 1.0); }, kPi - 0.2, true);
}

TEST(TrackingConvergence, ReversingLineEitherWay) {
  // A reference driving backwards: facing theta_d the robot backs with it
  // (reverse, theta_e -> 0, v < 0); facing its direction of travel it drives
  // forwards (forward, theta_e -> pi, v > 0). No switches.
  TrackingParams tp;
  tp.origin_m = Vec2(0.0, -5.0);
  const auto ref = [](double t) { return LineReference(t, -1.0); };
  ExpectMovingConvergence(tp, ref, 0.2, true, true);
  ExpectMovingConvergence(tp, ref, kPi - 0.2, false, true);
}

TEST(TrackingConvergence, CircleForwardAndReverse) {
  TrackingParams tp;
  tp.origin_m = Vec2(0.0, 0.0);  // the circle's centre: rho stays near 3 m
  const auto ref = [](double t) { return CircleReference(t, 3.0, 1.0); };
  ExpectMovingConvergence(tp, ref, -0.3, false);
  ExpectMovingConvergence(tp, ref, kPi + 0.3, true);
}

TEST(TrackingConvergence, HeadingModeAlignsAStationaryReference) {
  // On the target with a heading error: the heading mode takes over at once,
  // s_theta reaches 0 in T = ln(1 + q2 |s_theta(0)| / p2) / q2, then
  // theta_e' = -k3 theta_e. The robot must stay in the deadband (it stops).
  TrackingParams tp;
  tp.origin_m = Vec2(-5.0, -5.0);
  const RobotParams rp;
  const Reference point = StationaryReference(0.0, 0.0, 0.3);
  for (const double offset : {2.5, -2.5, 1.0, -1.0, kPi - 0.01}) {
    SCOPED_TRACE(testing::Message() << "heading offset " << offset);
    const double k3 = tp.k3_heading_per_s;
    const double s_theta0 = k3 * WrapToPi(offset);
    const double reach =
        std::log(1.0 + tp.q_diag.y() * std::abs(s_theta0) / tp.p_diag.y()) / tp.q_diag.y();
    const double settle =
        reach + std::log(std::abs(WrapToPi(offset)) / tp.phi_deadband_rad) / k3 + 0.5;
    bool always_heading = true;
    double max_theta_e_after_settle = 0.0;
    double max_speed = 0.0;
    RunClosedLoop(
        tp, rp, PoseNear(point, 0.01, -0.01, offset), [&](double) { return point; }, 0.01, 10,
        settle + 2.0,
        [&](double t, const RobotState& r, const TrackingOutput& out) {
          always_heading = always_heading && out.mode == TrackingMode::kHeading;
          max_speed = std::max(max_speed, std::abs(r.v_mps));
          if (t >= settle) {
            max_theta_e_after_settle =
                std::max(max_theta_e_after_settle, std::abs(out.theta_e_rad));
          }
          return true;
        });
    EXPECT_TRUE(always_heading);
    EXPECT_LT(max_theta_e_after_settle, tp.phi_deadband_rad);
    // Turning on the spot: the speed chatters at the O(p1 dt) level only.
    EXPECT_LT(max_speed, 2.0 * tp.p_diag.x() * 0.01);
  }
}

// ---------------------------------------------------------------------------
// Discrete time: the tracker sampled every dt, torques held (section 9)
// ---------------------------------------------------------------------------

// Heading mode on the target, moving radially at v0 with theta_e = 0: then
// s_1 = v, s_theta = 0, b = 0, no limit is active and the world integrates
// the held acceleration exactly, so the sampled loop is exactly
//   v_{k+1} = v_k - dt (q1 v_k + p1 switching(v_k)).
struct HeadingStop {
  std::vector<double> v;      // v at each sample
  std::vector<double> v_dot;  // commanded v' at each sample
};

HeadingStop RunHeadingStop(const TrackingParams& tp, double v0_mps, double dt_s,
                           double duration_s) {
  const RobotParams rp;
  const Reference point = StationaryReference(0.0, 0.0, 0.25 * kPi);  // heading radial from o
  RobotState robot = PoseNear(point, 0.0, 0.0, 0.0);
  robot.v_mps = v0_mps;
  HeadingStop out;
  RunClosedLoop(
      tp, rp, robot, [&](double) { return point; }, dt_s, 10, duration_s,
      [&](double, const RobotState& r, const TrackingOutput& o) {
        EXPECT_EQ(o.mode, TrackingMode::kHeading);
        out.v.push_back(r.v_mps);
        out.v_dot.push_back(o.z_dot_cmd.x());
        return true;
      });
  return out;
}

TEST(TrackingDiscreteTime, SgnSettlesOnThePeriodTwoCycle) {
  // v -> (1 - q dt) v - p dt sgn(v) has the 2-cycle +-a, a = p dt/(2 - q dt),
  // attracting with factor (1 - q dt)^2 per two samples (q dt < 1). The
  // commanded acceleration then flips between +-(q a + p) every sample.
  TrackingParams tp;
  tp.origin_m = Vec2(-5.0, -5.0);
  const double dt = 0.01;
  const double q = tp.q_diag.x();
  const double p = tp.p_diag.x();
  const double a = p * dt / (2.0 - q * dt);
  const HeadingStop run = RunHeadingStop(tp, 0.3, dt, 3.0);
  const size_t late = run.v.size() - 100;  // the last second
  for (size_t k = late; k < run.v.size(); ++k) {
    ASSERT_NEAR(std::abs(run.v[k]), a, 1e-9) << "k = " << k;
    ASSERT_LT(run.v[k] * run.v[k - 1], 0.0);
    ASSERT_NEAR(std::abs(run.v_dot[k]), q * a + p, 1e-6);
    ASSERT_LT(run.v_dot[k] * run.v_dot[k - 1], 0.0);
  }
}

TEST(TrackingDiscreteTime, BoundaryLayerLandsWithoutChattering) {
  // With sat(s/phi), phi = p dt/(1 - q dt), the sampled map inside the layer
  // is v -> (1 - q dt - p dt/phi) v = 0: one sample after entering the layer
  // s_1 is 0 and stays there, and v never changes sign on the way.
  TrackingParams tp;
  tp.origin_m = Vec2(-5.0, -5.0);
  const double dt = 0.01;
  const double q = tp.q_diag.x();
  const double p = tp.p_diag.x();
  tp.boundary_layer.x() = p * dt / (1.0 - q * dt);
  const double v0 = 0.3;
  const HeadingStop run = RunHeadingStop(tp, v0, dt, 1.0);
  // Outside the layer it is the sgn law, which takes T = ln(1 + q v0/p)/q to
  // reach 0; entering the layer is no later, landing one sample after.
  const double reach = std::log(1.0 + q * v0 / p) / q;
  const size_t landed = static_cast<size_t>(std::ceil(reach / dt)) + 2;
  ASSERT_LT(landed, run.v.size());
  for (size_t k = 0; k < run.v.size(); ++k) {
    ASSERT_GE(run.v[k], -1e-15) << "k = " << k;  // 0 up to rounding once landed
    if (k >= landed) {
      ASSERT_LT(std::abs(run.v[k]), 1e-12) << "k = " << k;
      ASSERT_LT(std::abs(run.v_dot[k]), 1e-9) << "k = " << k;
    }
  }
}

// ---------------------------------------------------------------------------
// Robustness
// ---------------------------------------------------------------------------

TEST(TrackingRobustness, BoundedDisturbanceBelowPKeepsTheErrorBounded) {
  // tau_d enters as s' = -Q s - P sgn(s) - A H^{-1} tau_d. With |tau_d| <= a
  // per wheel, |v'_d| <= 2a/(m r_w), |omega'_d| <= 2ab/(I r_w); with
  // |A_01| <= k0 sqrt 2 and |d| <= 1 + k0 sqrt 2 the reaching condition
  // |A H^{-1} tau_d|_i < p_i holds for a below a_max. Use half of it.
  TrackingParams tp;
  tp.origin_m = Vec2(0.0, -5.0);
  const RobotParams rp;
  const double k0s2 = tp.k0 * std::sqrt(2.0);
  const double per_a_v = 2.0 / (rp.mass_kg * rp.wheel_radius_m);
  const double per_a_w = 2.0 * rp.half_axle_m / (rp.inertia_kgm2 * rp.wheel_radius_m);
  const double a_max = std::min(tp.p_diag.x() / (per_a_v + k0s2 * per_a_w),
                                tp.p_diag.y() / ((1.0 + k0s2) * per_a_w));
  DisturbanceParams dist;
  dist.kind = DisturbanceKind::kRandom;
  dist.amplitude_Nm = Vec2(0.5 * a_max, 0.5 * a_max);
  dist.frequency_hz = 20.0;
  dist.seed = 7;
  for (const double heading : {0.2, kPi - 0.2}) {
    SCOPED_TRACE(testing::Message() << "heading offset " << heading);
    double late_max_error = 0.0;
    double late_max_s = 0.0;
    const auto ref = [](double t) { return LineReference(t, 1.0); };
    RunClosedLoop(
        tp, rp, PoseNear(ref(0.0), -0.5, 0.5, heading), ref, 0.001, 1, 10.0,
        [&](double t, const RobotState& r, const TrackingOutput& out) {
          if (t < 5.0) return true;
          const Reference rf = ref(t);
          late_max_error = std::max(late_max_error, std::hypot(r.x_m - rf.x_m, r.y_m - rf.y_m));
          late_max_s = std::max(late_max_s, out.s.cwiseAbs().maxCoeff());
          return true;
        },
        dist);
    EXPECT_LT(late_max_error, 0.2 * tp.rho_deadband_m);
    // Sliding is kept: s stays within the O(dt) band (p dt per step, plus
    // the disturbance, itself below p).
    EXPECT_LT(late_max_s, 20.0 * tp.p_diag.maxCoeff() * 0.001);
  }
}

}  // namespace
}  // namespace formation
