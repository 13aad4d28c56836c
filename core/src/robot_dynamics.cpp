#include "formation/robot_dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace formation {

namespace {

// SplitMix64 finaliser: a bijective 64-bit mix, good enough to decorrelate
// neighbouring counters.
std::uint64_t Mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Uniform in [-1, 1] from the counter (seed, robot, index, wheel).
double HashUniform(std::uint64_t seed, int robot_id, std::int64_t index, int wheel) {
  std::uint64_t h = Mix64(seed);
  h = Mix64(h ^ static_cast<std::uint64_t>(static_cast<std::int64_t>(robot_id)));
  h = Mix64(h ^ static_cast<std::uint64_t>(index));
  h = Mix64(h ^ static_cast<std::uint64_t>(wheel));
  // 53 random bits -> [0, 1], then -> [-1, 1].
  const double u = static_cast<double>(h >> 11) / static_cast<double>((1ull << 53) - 1);
  return 2.0 * u - 1.0;
}

// sin(x)/x, with its series near 0 (error < 1e-17 for |x| < 1e-4).
double Sinc(double x) {
  if (std::abs(x) < 1e-4) return 1.0 - x * x / 6.0;
  return std::sin(x) / x;
}

}  // namespace

WheelTorques DisturbanceTorque(const DisturbanceParams& disturbance, double t_s, int robot_id) {
  const Vec2& a = disturbance.amplitude_Nm;
  switch (disturbance.kind) {
    case DisturbanceKind::kNone:
      return {};
    case DisturbanceKind::kConstant:
      return {a.x(), a.y()};
    case DisturbanceKind::kSinusoidal: {
      const double s = std::sin(2.0 * std::numbers::pi * disturbance.frequency_hz * t_s);
      return {a.x() * s, a.y() * s};
    }
    case DisturbanceKind::kRandom: {
      // Piecewise constant, redrawn every 1/f seconds; f <= 0: one draw.
      const double f = disturbance.frequency_hz;
      const std::int64_t index =
          f > 0.0 ? static_cast<std::int64_t>(std::floor(t_s * f)) : std::int64_t{0};
      return {a.x() * HashUniform(disturbance.seed, robot_id, index, 0),
              a.y() * HashUniform(disturbance.seed, robot_id, index, 1)};
    }
  }
  return {};
}

Eigen::Matrix2d InertiaMatrixH(const RobotParams& robot) {
  // Eq. 10 with q' = S(q) z: tau_L + tau_R = m r_w v', tau_R - tau_L = I r_w omega' / b.
  const double lin = 0.5 * robot.mass_kg * robot.wheel_radius_m;
  const double ang = 0.5 * robot.inertia_kgm2 * robot.wheel_radius_m / robot.half_axle_m;
  Eigen::Matrix2d h;
  h << lin, -ang,  //
      lin, ang;
  return h;
}

Eigen::Vector2d Accelerations(const RobotParams& robot, const WheelTorques& net) {
  // m v' = (tau_R + tau_L)/r_w, I omega' = b (tau_R - tau_L)/r_w.
  const double r = robot.wheel_radius_m;
  return {(net.right_Nm + net.left_Nm) / (robot.mass_kg * r),
          robot.half_axle_m * (net.right_Nm - net.left_Nm) / (robot.inertia_kgm2 * r)};
}

WheelTorques TorquesForAccelerations(const RobotParams& robot, const Eigen::Vector2d& z_dot) {
  const Eigen::Vector2d tau = InertiaMatrixH(robot) * z_dot;
  return {tau.x(), tau.y()};
}

Eigen::Vector2d WheelSpeeds(const RobotParams& robot, double v_mps, double omega_radps) {
  const double r = robot.wheel_radius_m;
  const double b = robot.half_axle_m;
  return {(v_mps - b * omega_radps) / r, (v_mps + b * omega_radps) / r};
}

TorqueBounds WheelTorqueBounds(const ActuatorParams& actuator, double wheel_speed_radps) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  switch (actuator.kind) {
    case ActuatorKind::kUnlimited:
      return {-kInf, kInf};
    case ActuatorKind::kTorqueLimit:
      return {-actuator.max_torque_Nm, actuator.max_torque_Nm};
    case ActuatorKind::kDcMotor: {
      // Full voltage either way: tau = stall (+-1 - w/w0), then the current
      // limit |tau| <= max.
      const double w = wheel_speed_radps / actuator.no_load_speed_radps;
      const double m = actuator.max_torque_Nm;
      const double lo = std::clamp(actuator.stall_torque_Nm * (-1.0 - w), -m, m);
      const double hi = std::clamp(actuator.stall_torque_Nm * (1.0 - w), -m, m);
      return {lo, hi};
    }
  }
  return {-kInf, kInf};
}

WheelTorques SaturateTorques(const RobotParams& robot, const RobotState& state,
                             const WheelTorques& commanded) {
  if (robot.actuator.kind == ActuatorKind::kUnlimited) return commanded;
  const Eigen::Vector2d w = WheelSpeeds(robot, state.v_mps, state.omega_radps);
  const TorqueBounds left = WheelTorqueBounds(robot.actuator, w.x());
  const TorqueBounds right = WheelTorqueBounds(robot.actuator, w.y());
  return {std::clamp(commanded.left_Nm, left.lo_Nm, left.hi_Nm),
          std::clamp(commanded.right_Nm, right.lo_Nm, right.hi_Nm)};
}

WheelTorques ScaleTorquesIntoLimits(const RobotParams& robot, const RobotState& state,
                                    const WheelTorques& commanded) {
  if (robot.actuator.kind == ActuatorKind::kUnlimited) return commanded;
  const Eigen::Vector2d w = WheelSpeeds(robot, state.v_mps, state.omega_radps);
  const TorqueBounds bounds[2] = {WheelTorqueBounds(robot.actuator, w.x()),
                                  WheelTorqueBounds(robot.actuator, w.y())};
  const double tau[2] = {commanded.left_Nm, commanded.right_Nm};
  double k = 1.0;
  for (int i = 0; i < 2; ++i) {
    // Zero torque outside the range: no common factor helps, clip per wheel.
    if (bounds[i].lo_Nm > 0.0 || bounds[i].hi_Nm < 0.0) {
      return SaturateTorques(robot, state, commanded);
    }
    if (tau[i] > bounds[i].hi_Nm) k = std::min(k, bounds[i].hi_Nm / tau[i]);
    if (tau[i] < bounds[i].lo_Nm) k = std::min(k, bounds[i].lo_Nm / tau[i]);
  }
  if (k >= 1.0) return commanded;
  // k tau is inside both ranges up to rounding; the final clamp makes the
  // bound exact so that no wheel ever exceeds it.
  return {std::clamp(k * tau[0], bounds[0].lo_Nm, bounds[0].hi_Nm),
          std::clamp(k * tau[1], bounds[1].lo_Nm, bounds[1].hi_Nm)};
}

RobotState SaturateVelocities(const RobotParams& robot, const RobotState& state) {
  RobotState out = state;
  out.v_mps = std::clamp(state.v_mps, -robot.max_speed_mps, robot.max_speed_mps);
  out.omega_radps =
      std::clamp(state.omega_radps, -robot.max_turn_rate_radps, robot.max_turn_rate_radps);
  return out;
}

RobotState AdvancePoseExact(const RobotState& state, double v_mps, double omega_radps, double h_s) {
  // Exact solution of x' = v cos(theta), y' = v sin(theta), theta' = omega
  // for constant (v, omega):
  //   x += v/omega (sin(theta + omega h) - sin theta)
  //      = v h cos(theta + omega h/2) sinc(omega h/2), likewise for y.
  const double half = 0.5 * omega_radps * h_s;
  const double chord = v_mps * h_s * Sinc(half);
  const double mid = state.theta_rad + half;
  RobotState out = state;
  out.x_m = state.x_m + chord * std::cos(mid);
  out.y_m = state.y_m + chord * std::sin(mid);
  out.theta_rad = state.theta_rad + omega_radps * h_s;
  return out;
}

RobotState StepRobot(const RobotParams& robot, const RobotState& state, const WheelTorques& applied,
                     const WheelTorques& disturbance, double dt_s, int substeps) {
  const int n = std::max(substeps, 1);
  const double h = dt_s / n;
  const bool limited = robot.actuator.kind != ActuatorKind::kUnlimited;
  // Eq. 10: z' = H^{-1} (tau_con - tau_d), constant while the torques are
  // held (unlimited actuators) or over one substep (the deliverable torque
  // depends on the wheel speeds).
  auto net_accelerations = [&](const RobotState& at) {
    const WheelTorques motor = limited ? SaturateTorques(robot, at, applied) : applied;
    return Accelerations(
        robot, {motor.left_Nm - disturbance.left_Nm, motor.right_Nm - disturbance.right_Nm});
  };
  RobotState s = SaturateVelocities(robot, state);
  Eigen::Vector2d z_dot = net_accelerations(s);
  for (int i = 0; i < n; ++i) {
    if (limited && i > 0) z_dot = net_accelerations(s);
    RobotState next = s;
    next.v_mps = s.v_mps + h * z_dot.x();
    next.omega_radps = s.omega_radps + h * z_dot.y();
    next = SaturateVelocities(robot, next);
    const double v_mean = 0.5 * (s.v_mps + next.v_mps);
    const double omega_mean = 0.5 * (s.omega_radps + next.omega_radps);
    const RobotState pose = AdvancePoseExact(s, v_mean, omega_mean, h);
    next.x_m = pose.x_m;
    next.y_m = pose.y_m;
    next.theta_rad = pose.theta_rad;
    s = next;
  }
  return s;
}

}  // namespace formation
