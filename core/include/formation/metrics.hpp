// Measures of a formation: the properties the paper's figures show and the
// tests check (regular polygon of the predicted radius, clearances).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "formation/navigation.hpp"
#include "formation/tracking.hpp"

namespace formation {

/// max(a, b) for a measure where larger is worse (an error, a speed, a
/// torque): a NaN operand gives +inf. std::max drops a NaN operand (every
/// comparison with it is false), so a diverged team would measure as a
/// perfect formation at rest; with finite operands the result is std::max's.
double WorstOf(double a, double b);

/// Geometry of the active agents about the centre at one instant.
struct FormationShape {
  double predicted_radius_m = 0.0;  ///< r* for the number of agents (force balance)
  double max_radius_error_m = 0.0;  ///< max_k | |p_k - c| - r* |
  double max_gap_error_rad = 0.0;   ///< max over neighbours of |gap - 2 pi / N|
  double min_pair_distance_m = std::numeric_limits<double>::infinity();
};

/// Measures the shape of `team` about centre c_m against the predicted
/// radius r* (EquilibriumRadius for team.size() agents). `scratch` is reused
/// to avoid allocation.
FormationShape MeasureShape(double predicted_radius_m, std::span<const PeerState> team,
                            const Vec2& c_m, std::vector<double>& scratch);

/// The same, computing r* from the formation's gains (a bisection per call).
FormationShape MeasureShape(const FormationParams& formation, double charge_C,
                            std::span<const PeerState> team, const Vec2& c_m,
                            std::vector<double>& scratch);

/// Signed distance of the closest agent to any obstacle boundary (< 0: inside).
double MinObstacleClearance(std::span<const Obstacle> obstacles, std::span<const PeerState> team);

/// Tolerances that define "the formation has converged".
struct ConvergenceTolerance {
  double radius_fraction = 0.05;         ///< |r - r*| <= fraction * r*
  double gap_rad = 0.17453292519943295;  ///< |gap - 2 pi/N| <= 10 degrees
};

/// Accumulates run metrics sample by sample.
class RunMetrics {
 public:
  explicit RunMetrics(ConvergenceTolerance tolerance = {}) : tolerance_(tolerance) {}

  /// Adds the sample at t_s of the active team about centre c_m.
  void Add(const NavigationModel& model, double t_s, std::span<const PeerState> team,
           const Vec2& c_m);

  double min_pair_distance_m() const { return min_pair_distance_m_; }
  double min_obstacle_clearance_m() const { return min_clearance_m_; }
  /// Time from which the formation stayed within tolerance to the end;
  /// negative if the last sample was not within tolerance.
  double converged_since_s() const { return in_tolerance_ ? converged_since_s_ : -1.0; }
  const FormationShape& last_shape() const { return last_shape_; }
  int last_team_size() const { return last_team_size_; }

 private:
  ConvergenceTolerance tolerance_;
  std::vector<double> scratch_;
  // r* of the last team size seen, and the gains it was computed for: the
  // team size changes only when a robot leaves, so r* is solved a few times
  // per run instead of at every sample.
  FormationParams radius_formation_;
  double radius_charge_C_ = 0.0;
  int radius_n_agents_ = -1;
  double radius_m_ = 0.0;
  double min_pair_distance_m_ = std::numeric_limits<double>::infinity();
  double min_clearance_m_ = std::numeric_limits<double>::infinity();
  bool in_tolerance_ = false;
  double converged_since_s_ = 0.0;
  int last_team_size_ = -1;
  FormationShape last_shape_;
};

/// What a navigation team has settled into at the end of a run
/// (docs/model.md#end-states). Eqs. 2-3 have more than one stable
/// equilibrium: besides the regular N-gon of radius r*, a team can end with
/// one agent held at the centre (attraction and the ring's repulsion both
/// vanish there) and the N-1 others on a regular ring around it.
enum class EndStateKind : std::uint8_t {
  kPolygon = 0,           ///< regular N-gon of radius r*, at rest about the centre
  kCentreTrapped = 1,     ///< one agent at the centre, a regular (N-1)-gon around it
  kOtherEquilibrium = 2,  ///< at rest about the centre, but neither of the above
  kNotConverged = 3,      ///< still moving relative to the centre
  /// one agent off the ring at the outer edge of an obstacle's influence zone
  /// (ClassifyTeamEndState only: it needs the obstacles)
  kStraggler = 4,
};

/// "polygon", "centre_trapped", "other_equilibrium", "not_converged", "straggler".
const char* EndStateName(EndStateKind kind);

/// Thresholds of ClassifyEndState.
struct EndStateTolerance {
  double radius_fraction = 0.05;         ///< ring radii within this fraction of the predicted one
  double gap_rad = 0.17453292519943295;  ///< angular gaps within this of 2 pi / ring size [rad]
  double centre_fraction = 0.1;          ///< an agent nearer the centre than this * alpha is at it
  double rest_speed_fraction = 0.01;     ///< at rest: |v_k - v_c| <= this * alpha per second
  /// at a zone's edge: | boundary distance - r_a | <= this * r_a (kStraggler) [1]
  double zone_edge_fraction = 0.25;
  /// detached: the nearest team mate farther than this * r* (kStraggler) [1]
  double detach_factor = 2.0;
};

/// The end state of a team and the measures it was decided on.
struct EndState {
  EndStateKind kind = EndStateKind::kNotConverged;
  std::vector<int> trapped_robots;       ///< ids of the agents at the centre (kCentreTrapped)
  std::vector<int> straggler_robots;     ///< id of the agent at a zone's edge (kStraggler)
  int ring_size = 0;                     ///< agents on the ring (N, or N-1 when trapped)
  double predicted_ring_radius_m = 0.0;  ///< force-balance radius of that ring [m]
  double max_ring_radius_error_m = 0.0;  ///< max | |p_k - c| - predicted | over the ring [m]
  double max_ring_gap_error_rad = 0.0;   ///< max |gap - 2 pi / ring size| over the ring [rad]
  double max_relative_speed_mps = 0.0;   ///< max_k |v_k - v_c| over the whole team [m/s]
};

/// Classifies the team's state about the centre c_m moving at v_c_mps
/// (free of obstacles' influence: the avoidance forces are not modelled).
/// A non-finite position or velocity (a diverged run) gives kNotConverged
/// with every measure +inf.
EndState ClassifyEndState(const FormationParams& formation, double charge_C,
                          std::span<const PeerState> team, const Vec2& c_m, const Vec2& v_c_mps,
                          const EndStateTolerance& tolerance = {});

/// The end state of a team among obstacles, e.g. the robots of an integrated
/// run about their centroid. First ClassifyEndState; a team of three or more
/// that it does not call a polygon or centre-trapped is a straggler
/// (kStraggler) when exactly one agent is detached, its nearest team mate
/// farther than detach_factor r* (in a regular N-gon the nearest is
/// 2 r* sin(pi / N) <= sqrt(3) r* away), and that agent lies at the outer
/// edge of an influence zone (its boundary distance within
/// zone_edge_fraction r_a of r_a), where the avoidance field that deflected
/// it fades out; moving or not (a straggler creeps).
EndState ClassifyTeamEndState(const FormationParams& formation, double charge_C,
                              std::span<const Obstacle> obstacles, std::span<const PeerState> team,
                              const Vec2& c_m, const Vec2& v_c_mps,
                              const EndStateTolerance& tolerance = {});

/// Tracking statistics of one robot in one mode.
struct ModeErrorStats {
  long long samples = 0;
  Eigen::Vector3d sum_sq = Eigen::Vector3d::Zero();   ///< sums of rho_e^2, phi_e^2, theta_e^2
  Eigen::Vector3d max_abs = Eigen::Vector3d::Zero();  ///< max |rho_e|, |phi_e|, |theta_e|
  Eigen::Vector3d Rms() const {
    return samples > 0 ? Eigen::Vector3d((sum_sq / static_cast<double>(samples)).cwiseSqrt())
                       : Eigen::Vector3d::Zero();
  }
};

/// Execution-layer metrics of one robot over a run.
struct RobotTrackingStats {
  int robot_id = 0;
  std::array<ModeErrorStats, 3> by_mode{};  ///< indexed by TrackingMode
  int mode_switches = 0;
  double peak_torque_Nm = 0.0;  ///< max |tau_L|, |tau_R|
  double saturated_s = 0.0;     ///< time with |v| or |omega| at its limit
  /// Time each wheel's torque (left, right) was at or beyond the actuator's
  /// range at the wheel speed of the sample (always 0 without an actuator
  /// model) [s]
  std::array<double, 2> torque_saturated_s{};
  /// Largest amount by which a commanded wheel torque lay outside the
  /// actuator's range (0 when the controller respects it) [N m]
  double max_torque_excess_Nm = 0.0;
  double max_speed_mps = 0.0;           ///< max |v| seen
  double max_turn_rate_radps = 0.0;     ///< max |omega| seen
  double max_batch_end_error_m = 0.0;   ///< max |p - p_ref| at the last sample of a batch
  double final_position_error_m = 0.0;  ///< |p - p_ref| at the last sample
};

/// Accumulates the execution-layer metrics of a robot team.
class TrackingMetrics {
 public:
  explicit TrackingMetrics(const std::vector<int>& robot_ids);

  /// Adds one robot's sample: its true state, the reference and the tracker's
  /// output; `batch_end` marks the last sample of a batch.
  void Add(int robot_id, const RobotState& pose, const Reference& ref, const TrackingOutput& out,
           const RobotParams& limits, double dt_s, bool batch_end);
  /// Adds the team geometry of the true robots at one sample.
  void AddTeam(std::span<const Vec2> positions, std::span<const Obstacle> obstacles);

  const std::vector<RobotTrackingStats>& robots() const { return robots_; }
  double min_robot_distance_m() const { return min_distance_m_; }
  double min_robot_clearance_m() const { return min_clearance_m_; }
  /// Robot positions of the last AddTeam call.
  std::span<const Vec2> final_positions() const { return final_positions_; }

 private:
  std::vector<Vec2> final_positions_;
  std::vector<RobotTrackingStats> robots_;
  std::vector<int> last_mode_;
  double min_distance_m_ = std::numeric_limits<double>::infinity();
  double min_clearance_m_ = std::numeric_limits<double>::infinity();
};

}  // namespace formation
