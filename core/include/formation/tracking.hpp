// Execution layer, part 2: sliding-mode trajectory tracking in polar
// coordinates (paper Section IV-B, Eqs. 11-14). The law is derived in
// docs/tracking.md (from docs/tracking.md#2-polar-coordinates-and-the-desired-trajectory on);
// every departure from the printed equations is listed there. Plain
// functions of (parameters, state); no allocation, no I/O.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "formation/robot_dynamics.hpp"
#include "formation/types.hpp"

namespace formation {

// ---------------------------------------------------------------------------
// Parameters
// ---------------------------------------------------------------------------

/// Gains and switching thresholds of Eqs. 12-14 (paper Section IV-B values).
struct TrackingParams {
  double k0 = 1.1;                   ///< k0 of the sliding surface [1]
  double k1_per_s = 2.0;             ///< k1: rho_e gain in s_rho [1/s]
  double k2_per_s = 2.0;             ///< k2: phi_e gain in s_phi [1/s]
  double k3_position_per_s = 0.002;  ///< k3 in the position modes, Eqs. 12-13 [1/s]
  double k3_heading_per_s = 2.0;     ///< k3 in the heading mode, Eq. 14 [1/s]
  Vec2 p_diag = Vec2(1.4, 0.9);      ///< diagonal of P (switching gain) [units of s']
  Vec2 q_diag = Vec2(18.0, 15.0);    ///< diagonal of Q (reaching gain) [1/s]
  double rho_deadband_m = 0.05;      ///< heading mode needs |rho_e| below this [m]
  double phi_deadband_rad = 0.005;   ///< heading mode needs |phi_e| below this [rad]
  Vec2 origin_m = Vec2::Zero();      ///< origin of the polar coordinates [m]
  /// rho is replaced by max(rho, min_rho_m) wherever the polar model divides
  /// by it (phi' = -v sin(phi - theta)/rho, the k0/rho term, M, N), so the
  /// torque stays finite at the singularity rho = 0. Equal to the position
  /// deadband: the polar model is not trusted closer to the origin than the
  /// tracker's own resolution. Inside the guard disc the closed-loop
  /// identity s' = -Q s - P sgn(s) is not claimed [m].
  double min_rho_m = 0.05;
  /// The surface couples omega' into s_2' with the factor
  /// d = 1 + k0 sgn(s_theta) eps a2, a2 = sin(phi - theta) sgn(rho_e) +
  /// cos(phi - theta) sgn(phi_e), |a2| <= sqrt(2). Where k0 |a2| > 1, s_2 is
  /// not monotone in omega and s = 0 may have no solution (docs/tracking.md,
  /// section 5). limit_k0 = true replaces k0 there by (1 - min_coupling)/|a2|,
  /// so |d| >= min_coupling everywhere and s' = -Q s - P sgn(s) is exact.
  bool limit_k0 = true;
  /// Lower bound on |d| kept by limit_k0. With limit_k0 = false, 1/d is
  /// replaced by d/min_coupling^2 for |d| < min_coupling (s_1' stays exact,
  /// s_2' is not enforced there) [1].
  double min_coupling = 0.2;
  /// Heading mode (Eq. 14) prints u_1 = 0, i.e. v' = v_d' = 0: a residual
  /// speed would carry the robot out of the deadband. true: s_1 = v - v_d is
  /// driven by the same law s_1' = -q1 s_1 - p1 sgn(s_1), so the robot stops
  /// while it turns. false: Eq. 14 as printed (s_1 = 0, v' = v_d').
  bool heading_mode_stops = true;
  /// For a stationary reference (point stabilisation) the forward/reverse
  /// choice made on entering the position modes is kept until the heading
  /// mode takes over. Without it the rule cos(theta_e) < 0 chatters at
  /// theta_e = +-pi/2 whenever the bearing to the target is perpendicular to
  /// theta_d, and the robot stalls there (docs/tracking.md, section 6).
  bool latch_direction_when_stationary = true;
  /// Forward -> reverse when cos(theta - TravelHeading) < -h, reverse ->
  /// forward when it is > h (moving references). 0 is the paper's rule [1].
  double direction_hysteresis = 0.0;
  /// The paper detects "v_d < 0" (the robot has to back) by cos(theta_e) < 0,
  /// which presumes that theta_d is the reference's direction of travel. For
  /// a reference that itself drives backwards (v_d < 0 along theta_d) that
  /// rule selects, in each half plane, the law whose heading attractor lies
  /// in the other one, and the mode chatters at theta_e = +-pi/2
  /// (docs/tracking.md, section 6). true: the heading error of the mode
  /// decision and of the position laws is measured from the direction of
  /// travel, TravelHeading(). false: from theta_d, as printed.
  bool direction_from_travel = true;
  /// A moving reference counts as driving backwards when its speed along
  /// theta_d is below -min_travel_speed_mps. Slower references keep theta_d
  /// (their direction of travel is not defined; the on-board reference
  /// holds its heading below the same 0.05 m/s) [m/s].
  double min_travel_speed_mps = 0.05;
  /// Boundary layer: sgn(s_i) of the reaching law is replaced by
  /// sat(s_i / phi_i), phi_i = boundary_layer[i]; 0 keeps sgn (the paper).
  /// Sampled with a zero-order hold every dt, sgn makes s_i settle on a
  /// period-2 cycle of amplitude p_i dt / (2 - q_i dt), with the torque
  /// flipping sign every sample; phi_i >= p_i dt / (1 - q_i dt) removes the
  /// cycle, the smallest such phi_i gives a one-sample (deadbeat) landing
  /// (docs/tracking.md, section 9) [units of s].
  Vec2 boundary_layer = Vec2::Zero();
  /// Dwell: after a mode change the new mode is kept for at least this many
  /// samples before SelectMode may pick another one (0: the paper, a mode
  /// can change at every sample). The scenario key is tracking.mode_dwell_s,
  /// rounded to samples [samples].
  int mode_dwell_samples = 0;
};

// ---------------------------------------------------------------------------
// Reference and polar quantities
// ---------------------------------------------------------------------------

/// The desired Cartesian trajectory at one instant, with its first (d) and
/// second (dd) time derivatives.
struct Reference {
  double x_m = 0.0;             ///< x_d [m]
  double y_m = 0.0;             ///< y_d [m]
  double theta_rad = 0.0;       ///< theta_d [rad]
  double xd_mps = 0.0;          ///< x_d' [m/s]
  double yd_mps = 0.0;          ///< y_d' [m/s]
  double thetad_radps = 0.0;    ///< theta_d' [rad/s]
  double xdd_mps2 = 0.0;        ///< x_d'' [m/s^2]
  double ydd_mps2 = 0.0;        ///< y_d'' [m/s^2]
  double thetadd_radps2 = 0.0;  ///< theta_d'' [rad/s^2]
  bool stationary = false;      ///< the reference does not move (enables the heading mode)
  /// Direction of travel stated by the reference's generator: +1 forwards
  /// along theta_d, -1 backwards, 0 (default, the paper's references): from
  /// the sign of its speed along theta_d (ReferenceDrivesBackwards). The
  /// governed reference (docs/tracking.md, section 17) sets it from the mode
  /// of its virtual robot, whose theta_d is a body heading [1].
  std::int8_t travel = 0;
};

/// Reference that holds the pose (x, y, theta); stationary.
Reference StationaryReference(double x_m, double y_m, double theta_rad);

/// Reference of a unicycle at `pose` (x, y, theta, v, omega) with
/// accelerations (v', omega'); stationary iff v = omega = v' = omega' = 0.
Reference UnicycleReference(const RobotState& pose, double v_dot_mps2, double omega_dot_radps2);

/// (rho, phi, theta) about an origin with first and second time derivatives.
struct PolarTrajectory {
  Eigen::Vector3d q = Eigen::Vector3d::Zero();       ///< (rho [m], phi [rad], theta [rad])
  Eigen::Vector3d q_dot = Eigen::Vector3d::Zero();   ///< time derivative of q
  Eigen::Vector3d q_ddot = Eigen::Vector3d::Zero();  ///< second time derivative of q
};

/// Desired polar quantities (rho_d, phi_d, theta_d) and their derivatives,
/// analytically from the Cartesian reference, relative to params.origin_m
/// (rho guarded by params.min_rho_m in the divisions).
PolarTrajectory DesiredPolar(const TrackingParams& params, const Reference& ref);

/// Wraps an angle to (-pi, pi].
double WrapToPi(double angle_rad);

/// Speed of the reference along its heading, v_d = x_d' cos theta_d +
/// y_d' sin theta_d [m/s].
double ReferenceSpeed(const Reference& ref);

/// The reference drives backwards: direction_from_travel, not stationary,
/// and ref.travel < 0, or (travel 0) ReferenceSpeed < -min_travel_speed_mps.
bool ReferenceDrivesBackwards(const TrackingParams& params, const Reference& ref);

/// Direction of travel of the reference: theta_d + pi if it drives
/// backwards, else theta_d. The forward law holds the robot's heading at it,
/// the reverse law at it + pi [rad].
double TravelHeading(const TrackingParams& params, const Reference& ref);

// ---------------------------------------------------------------------------
// Modes and controller state
// ---------------------------------------------------------------------------

enum class TrackingMode : std::uint8_t {
  kForward = 0,  ///< Eq. 12, surface s = M w, k3 = k3_position, heading from TravelHeading
  kReverse = 1,  ///< Eq. 13, surface s = N w, k3 = k3_position, heading from TravelHeading + pi
  kHeading = 2,  ///< Eq. 14, s = (v - v_d, s_theta), k3 = k3_heading
};

/// What the tracker remembers between samples.
struct TrackerState {
  TrackingMode mode = TrackingMode::kForward;
  int mode_switches = 0;          ///< number of mode changes since the start
  bool initialised = false;       ///< false until the first ComputeTracking call
  long long samples_in_mode = 0;  ///< samples since the last mode change (dwell)
};

/// Paper's mode logic: heading (Eq. 14) when |rho_e| < rho_deadband,
/// |phi_e| < phi_deadband and the reference is stationary; else reverse
/// (Eq. 13) if cos(theta - TravelHeading) < 0, else forward (Eq. 12); for a
/// reference driving forwards that is the paper's cos(theta_e) < 0.
/// `previous` adds the latch for stationary references, the optional
/// hysteresis and the optional dwell (mode_dwell_samples).
TrackingMode SelectMode(const TrackingParams& params, const RobotState& robot, const Reference& ref,
                        const TrackerState& previous);

struct TrackingOutput {
  /// tau_con = H z'_cmd (Eq. 11); with an actuator model, scaled into the
  /// wheels' torque range (ScaleTorquesIntoLimits)
  WheelTorques torques;
  WheelTorques torques_requested;               ///< H z'_cmd before any actuator limit
  bool torque_limited = false;                  ///< torques != torques_requested
  TrackingMode mode = TrackingMode::kForward;   ///< mode used for this sample
  Eigen::Vector2d s = Eigen::Vector2d::Zero();  ///< sliding variables of `mode`
  double s_theta = 0.0;                         ///< s_theta = theta_e' + k3 theta_e [rad/s]
  double rho_e_m = 0.0;                         ///< rho - rho_d [m]
  double phi_e_rad = 0.0;                       ///< wrap(phi - phi_d) [rad]
  /// wrap(theta - theta_d); settles near pi in the reverse mode [rad]
  double theta_e_rad = 0.0;
  /// heading error used by the law: wrap(theta - TravelHeading), reverse
  /// mode wrap(theta - TravelHeading - pi) [rad]
  double theta_e_control_rad = 0.0;
  /// commanded accelerations (v' [m/s^2], omega' [rad/s^2])
  Eigen::Vector2d z_dot_cmd = Eigen::Vector2d::Zero();
  double coupling = 1.0;         ///< d of s' = A z' + b (1 in the heading mode) [1]
  double k0 = 0.0;               ///< k0 actually used (position modes) [1]
  bool k0_limited = false;       ///< k0 was reduced by limit_k0
  bool coupling_damped = false;  ///< |d| < min_coupling (only with limit_k0 = false)
  bool rho_guarded = false;      ///< rho < min_rho_m: polar model guarded
};

/// Sliding variables s of `mode` for the robot state and reference at one
/// instant (forward: M(q_r) w, reverse: N(q_r) w, heading: (v - v_d, s_theta)).
Eigen::Vector2d SlidingVariables(const TrackingParams& params, const RobotState& robot,
                                 const Reference& ref, TrackingMode mode);

/// One sample of the tracker: selects the mode, then the computed torque
/// tau = H z'_cmd with z'_cmd = A^{-1}(-Q s - P sgn(s) - b), so that
/// s' = -Q s - P sgn(s) holds for the undisturbed model (docs/tracking.md).
/// With an actuator model in `robot_params` the torque is scaled into what
/// the wheels can deliver at the robot's present wheel speeds, keeping the
/// direction of z'_cmd (docs/tracking.md, section 14). Updates `state`
/// (mode, switch count, dwell).
TrackingOutput ComputeTracking(const TrackingParams& params, const RobotParams& robot_params,
                               const RobotState& robot, const Reference& ref, TrackerState& state);

}  // namespace formation
