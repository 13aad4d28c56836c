// Robot dynamics (Eqs. 8-10, docs/tracking.md#1-robot-dynamics-eqs-8-10): properties of the model
// and of the integration scheme of StepRobot, checked against closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "formation/robot_dynamics.hpp"
#include "test_support.hpp"

namespace formation {
namespace {

using test::kPi;

TEST(RobotDynamics, InertiaMatrixMatchesEquationsOfMotion) {
  const RobotParams p;
  const Eigen::Matrix2d h = InertiaMatrixH(p);
  // Equal torques drive straight: m v' = (tau_R + tau_L)/r_w, no turning.
  const Eigen::Vector2d straight = Accelerations(p, {1.0, 1.0});
  EXPECT_NEAR(straight.x(), 2.0 / (p.mass_kg * p.wheel_radius_m), 1e-12);
  EXPECT_NEAR(straight.y(), 0.0, 1e-12);
  // Opposite torques turn in place: I omega' = b (tau_R - tau_L)/r_w.
  const Eigen::Vector2d turn = Accelerations(p, {-1.0, 1.0});
  EXPECT_NEAR(turn.x(), 0.0, 1e-12);
  EXPECT_NEAR(turn.y(), 2.0 * p.half_axle_m / (p.inertia_kgm2 * p.wheel_radius_m), 1e-12);
  // H is the inverse map: H (v', omega') = (tau_L, tau_R).
  for (const Eigen::Vector2d& tau : {Eigen::Vector2d(0.3, -1.7), Eigen::Vector2d(2.0, 5.0)}) {
    const Eigen::Vector2d back = h * Accelerations(p, {tau.x(), tau.y()});
    EXPECT_NEAR(back.x(), tau.x(), 1e-12);
    EXPECT_NEAR(back.y(), tau.y(), 1e-12);
    const WheelTorques again = TorquesForAccelerations(p, Accelerations(p, {tau.x(), tau.y()}));
    EXPECT_NEAR(again.left_Nm, tau.x(), 1e-12);
    EXPECT_NEAR(again.right_Nm, tau.y(), 1e-12);
  }
}

TEST(RobotDynamics, ConstantVelocitiesFollowTheExactCircle) {
  const RobotParams p;
  RobotState s;
  s.x_m = 1.0;
  s.y_m = -2.0;
  s.theta_rad = 0.4;
  s.v_mps = 1.3;
  s.omega_radps = 0.7;
  const RobotState s0 = s;
  const double radius = s0.v_mps / s0.omega_radps;
  const Vec2 centre(s0.x_m - radius * std::sin(s0.theta_rad),
                    s0.y_m + radius * std::cos(s0.theta_rad));
  const double dt = 0.01;
  for (int k = 1; k <= 1000; ++k) {
    s = StepRobot(p, s, {}, {}, dt, 3);
    const double t = k * dt;
    const double theta = s0.theta_rad + s0.omega_radps * t;
    ASSERT_NEAR(s.theta_rad, theta, 1e-9);
    ASSERT_NEAR(s.x_m, centre.x() + radius * std::sin(theta), 1e-9);
    ASSERT_NEAR(s.y_m, centre.y() - radius * std::cos(theta), 1e-9);
    ASSERT_EQ(s.v_mps, s0.v_mps);
    ASSERT_EQ(s.omega_radps, s0.omega_radps);
  }
}

TEST(RobotDynamics, ZeroTurnRateIsAStraightLine) {
  const RobotParams p;
  RobotState s;
  s.theta_rad = -2.0;
  s.v_mps = -0.8;
  const RobotState s0 = s;
  for (int k = 1; k <= 500; ++k) {
    s = StepRobot(p, s, {}, {}, 0.01, 1);
    const double d = s0.v_mps * k * 0.01;
    ASSERT_NEAR(s.x_m, d * std::cos(s0.theta_rad), 1e-12);
    ASSERT_NEAR(s.y_m, d * std::sin(s0.theta_rad), 1e-12);
    ASSERT_EQ(s.theta_rad, s0.theta_rad);
  }
}

TEST(RobotDynamics, ArcIsContinuousAcrossTheSmallTurnSeries) {
  // The series branch (|omega h / 2| < 1e-4) and the closed form must agree
  // at the switch-over, and both must approach the straight line.
  RobotState s;
  s.theta_rad = 0.9;
  const double h = 0.01;
  const double omega_switch = 2.0 * 1e-4 / h;
  const RobotState below = AdvancePoseExact(s, 2.0, omega_switch * (1.0 - 1e-9), h);
  const RobotState above = AdvancePoseExact(s, 2.0, omega_switch * (1.0 + 1e-9), h);
  EXPECT_NEAR(below.x_m, above.x_m, 1e-14);
  EXPECT_NEAR(below.y_m, above.y_m, 1e-14);
  const RobotState line = AdvancePoseExact(s, 2.0, 0.0, h);
  EXPECT_NEAR(line.x_m, 2.0 * h * std::cos(0.9), 1e-15);
  EXPECT_NEAR(line.y_m, 2.0 * h * std::sin(0.9), 1e-15);
}

TEST(RobotDynamics, NonHolonomicConstraintHoldsAlongARun) {
  // Varying torques; every displacement must be along the mean heading of
  // its substep, i.e. the lateral velocity -x' sin(theta) + y' cos(theta)
  // integrates to zero over each substep.
  const RobotParams p;
  RobotState s;
  const double dt = 0.01;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * dt;
    const WheelTorques tau{3.0 * std::sin(1.3 * t), 2.0 * std::cos(0.7 * t) + 0.5};
    const RobotState next = StepRobot(p, s, tau, {}, dt, 1);
    const double mean_heading = 0.5 * (s.theta_rad + next.theta_rad);
    const double lateral =
        -(next.x_m - s.x_m) * std::sin(mean_heading) + (next.y_m - s.y_m) * std::cos(mean_heading);
    ASSERT_NEAR(lateral / dt, 0.0, 1e-12) << "step " << k;
    s = next;
  }
  // The run actually moved and turned.
  EXPECT_GT(std::hypot(s.x_m, s.y_m), 1.0);
  EXPECT_GT(std::abs(s.theta_rad), 1.0);
}

TEST(RobotDynamics, ConstantTorqueGivesConstantAcceleration) {
  const RobotParams p;
  const WheelTorques tau{0.1, 0.3};
  const Eigen::Vector2d a = Accelerations(p, tau);
  RobotState s;
  const double dt = 0.01;
  for (int k = 1; k <= 50; ++k) {
    s = StepRobot(p, s, tau, {}, dt, 4);
    ASSERT_NEAR(s.v_mps, a.x() * k * dt, 1e-12);
    ASSERT_NEAR(s.omega_radps, a.y() * k * dt, 1e-12);
  }
  ASSERT_LT(std::abs(s.v_mps), p.max_speed_mps);  // the check above was not saturated
}

TEST(RobotDynamics, VelocitiesNeverExceedLimits) {
  const RobotParams p;
  RobotState s;
  for (int k = 0; k < 3000; ++k) {
    // Large torques switching every 0.5 s, in both senses.
    const double sign = ((k / 50) % 2 == 0) ? 1.0 : -1.0;
    const WheelTorques tau{sign * 400.0, sign * ((k / 120) % 2 == 0 ? 900.0 : -700.0)};
    s = StepRobot(p, s, tau, {}, 0.01, 5);
    ASSERT_LE(std::abs(s.v_mps), p.max_speed_mps);
    ASSERT_LE(std::abs(s.omega_radps), p.max_turn_rate_radps);
  }
  // The limits were reached.
  RobotState full;
  full = StepRobot(p, full, {1000.0, 1000.0}, {}, 1.0, 10);
  EXPECT_EQ(full.v_mps, p.max_speed_mps);
  full = StepRobot(p, full, {-1000.0, 1000.0}, {}, 1.0, 10);
  EXPECT_EQ(full.omega_radps, p.max_turn_rate_radps);
}

TEST(RobotDynamics, DisturbanceOpposesTheControlTorque) {
  // Eq. 10: H z' + tau_d = tau_con, so tau_con = tau_d gives z' = 0.
  const RobotParams p;
  RobotState s;
  s.v_mps = 0.5;
  const WheelTorques tau{0.7, -0.2};
  const RobotState next = StepRobot(p, s, tau, tau, 0.1, 2);
  EXPECT_EQ(next.v_mps, s.v_mps);
  EXPECT_EQ(next.omega_radps, s.omega_radps);
}

TEST(RobotDynamics, DisturbanceKinds) {
  DisturbanceParams d;
  d.amplitude_Nm = Vec2(0.4, -0.2);
  d.frequency_hz = 2.0;
  d.kind = DisturbanceKind::kNone;
  EXPECT_EQ(DisturbanceTorque(d, 1.3, 1).left_Nm, 0.0);
  d.kind = DisturbanceKind::kConstant;
  EXPECT_EQ(DisturbanceTorque(d, 1.3, 1).left_Nm, 0.4);
  EXPECT_EQ(DisturbanceTorque(d, 1.3, 1).right_Nm, -0.2);
  d.kind = DisturbanceKind::kSinusoidal;
  const WheelTorques peak = DisturbanceTorque(d, 0.25 / d.frequency_hz, 1);  // quarter period
  EXPECT_NEAR(peak.left_Nm, 0.4, 1e-12);
  EXPECT_NEAR(peak.right_Nm, -0.2, 1e-12);
  EXPECT_NEAR(DisturbanceTorque(d, 1.0 / d.frequency_hz, 1).left_Nm, 0.0, 1e-12);
}

TEST(RobotDynamics, RandomDisturbanceIsBoundedReproducibleAndHeld) {
  DisturbanceParams d;
  d.kind = DisturbanceKind::kRandom;
  d.amplitude_Nm = Vec2(0.3, 0.6);
  d.frequency_hz = 10.0;
  d.seed = 42;
  const int n = 20000;
  double sum_left = 0.0;
  double max_left = 0.0;
  int differs_between_robots = 0;
  for (int k = 0; k < n; ++k) {
    const double t = (k + 0.5) / d.frequency_hz;
    const WheelTorques a = DisturbanceTorque(d, t, 3);
    ASSERT_LE(std::abs(a.left_Nm), d.amplitude_Nm.x());
    ASSERT_LE(std::abs(a.right_Nm), d.amplitude_Nm.y());
    // Reproducible: a pure function of its arguments.
    const WheelTorques again = DisturbanceTorque(d, t, 3);
    ASSERT_EQ(a.left_Nm, again.left_Nm);
    ASSERT_EQ(a.right_Nm, again.right_Nm);
    // Held over one period 1/f.
    const WheelTorques later = DisturbanceTorque(d, t + 0.4 / d.frequency_hz, 3);
    ASSERT_EQ(a.left_Nm, later.left_Nm);
    if (DisturbanceTorque(d, t, 4).left_Nm != a.left_Nm) ++differs_between_robots;
    sum_left += a.left_Nm;
    max_left = std::max(max_left, std::abs(a.left_Nm));
  }
  // Uniform on [-A, A]: mean near 0 (std of the mean A / sqrt(3 n)), range near A.
  EXPECT_LT(std::abs(sum_left / n), 5.0 * d.amplitude_Nm.x() / std::sqrt(3.0 * n));
  EXPECT_GT(max_left, 0.99 * d.amplitude_Nm.x());
  EXPECT_GT(differs_between_robots, n - 10);
  // Another seed gives another sequence.
  DisturbanceParams other = d;
  other.seed = 43;
  EXPECT_NE(DisturbanceTorque(other, 0.05, 3).left_Nm, DisturbanceTorque(d, 0.05, 3).left_Nm);
}

TEST(RobotDynamics, ThetaIsContinuous) {
  // Heading is not wrapped: a full turn accumulates 2 pi.
  const RobotParams p;
  RobotState s;
  s.omega_radps = 1.0;
  s = StepRobot(p, s, {}, {}, 2.0 * kPi, 100);
  EXPECT_NEAR(s.theta_rad, 2.0 * kPi, 1e-12);
  EXPECT_NEAR(s.x_m, 0.0, 1e-12);
  EXPECT_NEAR(s.y_m, 0.0, 1e-12);
}

}  // namespace
}  // namespace formation
