#include "formation/tracking.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace formation {

namespace {

constexpr double kPi = std::numbers::pi;

// sgn with sgn(0) = 0.
double Sgn(double x) {
  return static_cast<double>((x > 0.0) - (x < 0.0));
}

// sgn(s) of the reaching law, or sat(s / width) inside a boundary layer.
double Switching(double s, double width) {
  return width > 0.0 ? std::clamp(s / width, -1.0, 1.0) : Sgn(s);
}

// Everything the law needs at one instant: s, and s' = A z' + b with A upper
// triangular, A = [[1, a01], [0, d]] (docs/tracking.md, section 4).
struct Surface {
  Eigen::Vector2d s = Eigen::Vector2d::Zero();
  double a01 = 0.0;
  double d = 1.0;
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  double rho_e_m = 0.0;
  double phi_e_rad = 0.0;
  double theta_e_rad = 0.0;          // wrap(theta - theta_d)
  double theta_e_control_rad = 0.0;  // heading error of the law
  bool rho_guarded = false;
  double s_theta = 0.0;
  double k0 = 0.0;
  bool k0_limited = false;
};

// Heading mode (Eq. 14): s = (v - v_d, s_theta), s_theta = theta_e' + k3 theta_e.
Surface HeadingSurface(const TrackingParams& p, const RobotState& r, const Reference& ref) {
  Surface out;
  const double c = std::cos(ref.theta_rad);
  const double sn = std::sin(ref.theta_rad);
  const double k3 = p.k3_heading_per_s;
  const double e3 = WrapToPi(r.theta_rad - ref.theta_rad);
  const double e3_dot = r.omega_radps - ref.thetad_radps;
  // Desired speed along theta_d and its derivative.
  const double v_d = ReferenceSpeed(ref);
  const double v_d_dot =
      ref.xdd_mps2 * c + ref.ydd_mps2 * sn + ref.thetad_radps * (-ref.xd_mps * sn + ref.yd_mps * c);
  out.s.x() = p.heading_mode_stops ? r.v_mps - v_d : 0.0;
  out.s.y() = e3_dot + k3 * e3;
  out.s_theta = out.s.y();
  // s_1' = v' - v_d' (or s_1 = 0 and v' = v_d'), s_theta' = omega' - theta_d'' + k3 theta_e'.
  out.b.x() = -v_d_dot;
  out.b.y() = -ref.thetadd_radps2 + k3 * e3_dot;
  out.theta_e_rad = e3;
  out.theta_e_control_rad = e3;
  const Vec2 dr(r.x_m - p.origin_m.x(), r.y_m - p.origin_m.y());
  const Vec2 dd(ref.x_m - p.origin_m.x(), ref.y_m - p.origin_m.y());
  out.rho_e_m = dr.norm() - dd.norm();
  out.phi_e_rad = WrapToPi(std::atan2(dr.y(), dr.x()) - std::atan2(dd.y(), dd.x()));
  out.rho_guarded = dr.norm() < p.min_rho_m;
  return out;
}

// Position modes (Eqs. 12-13): s = T(q_r) w with T = M (eps = +1) or N (eps = -1).
Surface PositionSurface(const TrackingParams& p, const RobotState& r, const Reference& ref,
                        bool reverse) {
  Surface out;
  const double eps = reverse ? -1.0 : 1.0;
  const double k1 = p.k1_per_s;
  const double k2 = p.k2_per_s;
  const double k3 = p.k3_position_per_s;

  // Robot in polar coordinates and its polar rates r' = J(q) z.
  const double dx = r.x_m - p.origin_m.x();
  const double dy = r.y_m - p.origin_m.y();
  const double rho_true = std::hypot(dx, dy);
  out.rho_guarded = rho_true < p.min_rho_m;
  const double rho = std::max(rho_true, p.min_rho_m);
  const double phi = std::atan2(dy, dx);
  const double v = r.v_mps;
  const double omega = r.omega_radps;
  const double alpha = phi - r.theta_rad;
  const double C = std::cos(alpha);
  const double S = std::sin(alpha);
  const double rho_dot = v * C;                              // rho' = v cos(phi - theta)
  const double phi_dot = -v * S / rho;                       // phi' = -v sin(phi - theta)/rho
  const double alpha_dot = phi_dot - omega;                  // (phi - theta)'
  const double rho_dot_T = out.rho_guarded ? 0.0 : rho_dot;  // d/dt of the guarded rho

  // Desired polar trajectory.
  const PolarTrajectory d = DesiredPolar(p, ref);

  // Errors (reverse: heading measured from theta_d + pi) and their rates.
  const double e1 = rho_true - d.q.x();
  const double e2 = WrapToPi(phi - d.q.y());
  out.theta_e_rad = WrapToPi(r.theta_rad - d.q.z());
  // The law holds the heading TravelHeading (+ pi in reverse), i.e. theta_d
  // plus pi when exactly one of "reverse mode" and "reference drives
  // backwards" holds.
  const bool flipped = reverse != ReferenceDrivesBackwards(p, ref);
  const double e3 = flipped ? WrapToPi(r.theta_rad - d.q.z() - kPi) : out.theta_e_rad;
  const double e1_dot = rho_dot - d.q_dot.x();
  const double e2_dot = phi_dot - d.q_dot.y();
  const double e3_dot = omega - d.q_dot.z();
  out.rho_e_m = e1;
  out.phi_e_rad = e2;
  out.theta_e_control_rad = e3;

  // Eq. 12: s_rho, s_phi, s_theta and the vector w.
  const double s_rho = e1_dot + k1 * e1;
  const double s_phi = e2_dot + k2 * e2;
  const double s_theta = e3_dot + k3 * e3;
  out.s_theta = s_theta;
  const double sg_rho = Sgn(e1);
  const double sg_phi = Sgn(e2);
  const double sg_th = Sgn(s_theta);
  const double abs_th = std::abs(s_theta);

  // Coupling of omega' into s_2': d = 1 + k0 sgn(s_theta) eps a2 (section 4.4).
  const double a1 = C * sg_rho - S * sg_phi;
  const double a2 = S * sg_rho + C * sg_phi;  // a2' = a1 alpha'
  double k0 = p.k0;
  double k0_dot = 0.0;
  if (p.limit_k0 && std::abs(a2) * k0 > 1.0 - p.min_coupling) {
    k0 = (1.0 - p.min_coupling) / std::abs(a2);
    k0_dot = -(1.0 - p.min_coupling) * Sgn(a2) * a1 * alpha_dot / (a2 * a2);
    out.k0_limited = true;
  }
  out.k0 = k0;
  const Eigen::Vector3d w(s_rho + k0 * sg_rho * abs_th, s_phi + (k0 / rho) * sg_phi * abs_th,
                          s_theta);

  // T = M of Eq. 12 (eps = +1) or N of Eq. 13 (eps = -1), and its time
  // derivative T' (z enters through alpha' and rho').
  Eigen::Matrix<double, 2, 3> T;
  T << C, -rho * S, 0.0,  //
      eps * S, eps * rho * C, 1.0;
  Eigen::Matrix<double, 2, 3> T_dot;
  T_dot << -S * alpha_dot, -(rho_dot_T * S + rho * C * alpha_dot), 0.0,  //
      eps * C * alpha_dot, eps * (rho_dot_T * C - rho * S * alpha_dot), 0.0;
  out.s = T * w;

  // w' = G z' + g, sgn(.) held locally constant (docs/tracking.md, 4.3).
  // Parts of the error accelerations that do not contain z':
  //   rho''   = C v' - v S alpha'
  //   phi''   = -S v'/rho - v C alpha'/rho + v S rho'/rho^2
  //   theta'' = omega'
  const double e1_ddot0 = -v * S * alpha_dot - d.q_ddot.x();
  const double e2_ddot0 = -v * C * alpha_dot / rho + v * S * rho_dot_T / (rho * rho) - d.q_ddot.y();
  const double s_theta_dot0 = -d.q_ddot.z() + k3 * e3_dot;  // s_theta' = omega' + this
  const Eigen::Vector3d g(
      e1_ddot0 + k1 * e1_dot + k0 * sg_rho * sg_th * s_theta_dot0 + k0_dot * sg_rho * abs_th,
      e2_ddot0 + k2 * e2_dot +
          k0 * sg_phi * (sg_th * s_theta_dot0 / rho - abs_th * rho_dot_T / (rho * rho)) +
          k0_dot * sg_phi * abs_th / rho,
      s_theta_dot0);
  out.b = T_dot * w + T * g;

  // A = T G = [[1, k0 sgn(s_theta) a1], [0, 1 + k0 sgn(s_theta) eps a2]].
  out.a01 = k0 * sg_th * a1;
  out.d = 1.0 + k0 * sg_th * eps * a2;
  return out;
}

Surface EvaluateSurface(const TrackingParams& p, const RobotState& r, const Reference& ref,
                        TrackingMode mode) {
  switch (mode) {
    case TrackingMode::kHeading:
      return HeadingSurface(p, r, ref);
    case TrackingMode::kReverse:
      return PositionSurface(p, r, ref, true);
    case TrackingMode::kForward:
      break;
  }
  return PositionSurface(p, r, ref, false);
}

}  // namespace

double WrapToPi(double angle_rad) {
  // Most angles are already in (-pi, pi], where remainder(a, 2 pi) is a
  // itself (2 pi is exactly twice kPi, so |a / 2pi| <= 1/2 rounds to 0, a
  // tie at +pi going to the even 0): skip the library call.
  if (angle_rad > -kPi && angle_rad <= kPi) return angle_rad;
  double a = std::remainder(angle_rad, 2.0 * kPi);  // [-pi, pi]
  if (a <= -kPi) a += 2.0 * kPi;
  return a;
}

double ReferenceSpeed(const Reference& ref) {
  return ref.xd_mps * std::cos(ref.theta_rad) + ref.yd_mps * std::sin(ref.theta_rad);
}

bool ReferenceDrivesBackwards(const TrackingParams& params, const Reference& ref) {
  if (!params.direction_from_travel || ref.stationary) return false;
  if (ref.travel != 0) return ref.travel < 0;
  return ReferenceSpeed(ref) < -params.min_travel_speed_mps;
}

double TravelHeading(const TrackingParams& params, const Reference& ref) {
  return ReferenceDrivesBackwards(params, ref) ? ref.theta_rad + kPi : ref.theta_rad;
}

Reference StationaryReference(double x_m, double y_m, double theta_rad) {
  Reference ref;
  ref.x_m = x_m;
  ref.y_m = y_m;
  ref.theta_rad = theta_rad;
  ref.stationary = true;
  return ref;
}

Reference UnicycleReference(const RobotState& pose, double v_dot_mps2, double omega_dot_radps2) {
  const double c = std::cos(pose.theta_rad);
  const double s = std::sin(pose.theta_rad);
  const double v = pose.v_mps;
  const double w = pose.omega_radps;
  Reference ref;
  ref.x_m = pose.x_m;
  ref.y_m = pose.y_m;
  ref.theta_rad = pose.theta_rad;
  ref.xd_mps = v * c;
  ref.yd_mps = v * s;
  ref.thetad_radps = w;
  ref.xdd_mps2 = v_dot_mps2 * c - v * w * s;
  ref.ydd_mps2 = v_dot_mps2 * s + v * w * c;
  ref.thetadd_radps2 = omega_dot_radps2;
  ref.stationary = v == 0.0 && w == 0.0 && v_dot_mps2 == 0.0 && omega_dot_radps2 == 0.0;
  return ref;
}

PolarTrajectory DesiredPolar(const TrackingParams& params, const Reference& ref) {
  // d = p_d - o, rho = |d|, phi = atan2(d):
  //   rho'  = d.p'/rho                      phi'  = (d x p')/rho^2
  //   rho'' = (|p'|^2 + d.p'')/rho - rho'^2/rho
  //   phi'' = (d x p'')/rho^2 - 2 rho' phi'/rho
  const Vec2 d(ref.x_m - params.origin_m.x(), ref.y_m - params.origin_m.y());
  const Vec2 p_dot(ref.xd_mps, ref.yd_mps);
  const Vec2 p_ddot(ref.xdd_mps2, ref.ydd_mps2);
  const double rho_true = d.norm();
  const double rho = std::max(rho_true, params.min_rho_m);
  PolarTrajectory out;
  const double rho_dot = d.dot(p_dot) / rho;
  const double phi_dot = Cross(d, p_dot) / (rho * rho);
  out.q = Eigen::Vector3d(rho_true, std::atan2(d.y(), d.x()), ref.theta_rad);
  out.q_dot = Eigen::Vector3d(rho_dot, phi_dot, ref.thetad_radps);
  out.q_ddot = Eigen::Vector3d(
      (p_dot.squaredNorm() + d.dot(p_ddot)) / rho - rho_dot * rho_dot / rho,
      Cross(d, p_ddot) / (rho * rho) - 2.0 * rho_dot * phi_dot / rho, ref.thetadd_radps2);
  return out;
}

TrackingMode SelectMode(const TrackingParams& params, const RobotState& robot, const Reference& ref,
                        const TrackerState& previous) {
  if (previous.initialised && params.mode_dwell_samples > 0 &&
      previous.samples_in_mode < params.mode_dwell_samples) {
    return previous.mode;
  }
  const Vec2 dr(robot.x_m - params.origin_m.x(), robot.y_m - params.origin_m.y());
  const Vec2 dd(ref.x_m - params.origin_m.x(), ref.y_m - params.origin_m.y());
  const double rho_e = dr.norm() - dd.norm();
  const double phi_e = WrapToPi(std::atan2(dr.y(), dr.x()) - std::atan2(dd.y(), dd.x()));
  if (ref.stationary && std::abs(rho_e) < params.rho_deadband_m &&
      std::abs(phi_e) < params.phi_deadband_rad) {
    return TrackingMode::kHeading;  // Eq. 14
  }
  // cos of the heading error from the direction of travel: cos(theta_e) for a
  // reference that drives forwards (the paper's rule), -cos(theta_e) for one
  // that drives backwards.
  const double c = std::cos(robot.theta_rad - TravelHeading(params, ref));
  const bool was_position = previous.initialised && previous.mode != TrackingMode::kHeading;
  if (was_position && ref.stationary && params.latch_direction_when_stationary) {
    return previous.mode;
  }
  if (was_position && previous.mode == TrackingMode::kReverse) {
    return c > params.direction_hysteresis ? TrackingMode::kForward : TrackingMode::kReverse;
  }
  if (was_position) {
    return c < -params.direction_hysteresis ? TrackingMode::kReverse : TrackingMode::kForward;
  }
  return c < 0.0 ? TrackingMode::kReverse   // Eq. 13
                 : TrackingMode::kForward;  // Eq. 12
}

Eigen::Vector2d SlidingVariables(const TrackingParams& params, const RobotState& robot,
                                 const Reference& ref, TrackingMode mode) {
  return EvaluateSurface(params, robot, ref, mode).s;
}

TrackingOutput ComputeTracking(const TrackingParams& params, const RobotParams& robot_params,
                               const RobotState& robot, const Reference& ref, TrackerState& state) {
  const TrackingMode mode = SelectMode(params, robot, ref, state);
  if (state.initialised && mode != state.mode) {
    ++state.mode_switches;
    state.samples_in_mode = 0;
  }
  ++state.samples_in_mode;
  state.mode = mode;
  state.initialised = true;

  const Surface f = EvaluateSurface(params, robot, ref, mode);

  // Target s' = -Q s - P sgn(s) (or P sat(s/phi)); solve A z' = target - b
  // (A upper triangular).
  const Eigen::Vector2d target(
      -params.q_diag.x() * f.s.x() -
          params.p_diag.x() * Switching(f.s.x(), params.boundary_layer.x()),
      -params.q_diag.y() * f.s.y() -
          params.p_diag.y() * Switching(f.s.y(), params.boundary_layer.y()));
  const Eigen::Vector2d rhs = target - f.b;
  // Damped inverse for |d| < min_coupling (section 4.4). The relative margin
  // keeps |d| = min_coupling (the value limit_k0 produces, up to rounding)
  // on the exact branch; d = 0 is never inverted.
  const double c = params.min_coupling;
  const bool damped = std::abs(f.d) < c * (1.0 - 1e-9) || f.d == 0.0;
  const double inv_d = !damped ? 1.0 / f.d : (c > 0.0 ? f.d / (c * c) : 0.0);
  Eigen::Vector2d z_dot;
  z_dot.y() = rhs.y() * inv_d;
  z_dot.x() = rhs.x() - f.a01 * z_dot.y();

  TrackingOutput out;
  // Eq. 11: tau = H (z_d' + u) = H z'_cmd.
  out.torques_requested = TorquesForAccelerations(robot_params, z_dot);
  out.torques = ScaleTorquesIntoLimits(robot_params, robot, out.torques_requested);
  out.torque_limited = out.torques.left_Nm != out.torques_requested.left_Nm ||
                       out.torques.right_Nm != out.torques_requested.right_Nm;
  out.mode = mode;
  out.s = f.s;
  out.rho_e_m = f.rho_e_m;
  out.phi_e_rad = f.phi_e_rad;
  out.theta_e_rad = f.theta_e_rad;
  out.theta_e_control_rad = f.theta_e_control_rad;
  out.z_dot_cmd = z_dot;
  out.coupling = f.d;
  out.rho_guarded = f.rho_guarded;
  out.coupling_damped = damped;
  out.s_theta = f.s_theta;
  out.k0 = f.k0;
  out.k0_limited = f.k0_limited;
  return out;
}

}  // namespace formation
