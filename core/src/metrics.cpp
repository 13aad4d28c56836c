#include "formation/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace formation {

FormationShape MeasureShape(const FormationParams& formation, double charge_C,
                            std::span<const PeerState> team, const Vec2& c_m,
                            std::vector<double>& scratch) {
  FormationShape shape;
  const int n = static_cast<int>(team.size());
  shape.predicted_radius_m = EquilibriumRadius(formation, charge_C, n);
  scratch.clear();
  // Closest pair by squared distance, one square root at the end: sqrt is
  // correctly rounded and monotonic, so sqrt(min d^2) == min sqrt(d^2), the
  // same bits as taking the norm of every pair.
  double min_d2 = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    const Vec2 d = team[i].p_m - c_m;
    shape.max_radius_error_m =
        std::max(shape.max_radius_error_m, std::abs(d.norm() - shape.predicted_radius_m));
    scratch.push_back(std::atan2(d.y(), d.x()));
    const double xi = team[i].p_m.x(), yi = team[i].p_m.y();
    for (int j = i + 1; j < n; ++j) {
      const double dx = xi - team[j].p_m.x(), dy = yi - team[j].p_m.y();
      min_d2 = std::min(min_d2, dx * dx + dy * dy);
    }
  }
  if (n >= 2) shape.min_pair_distance_m = std::min(shape.min_pair_distance_m, std::sqrt(min_d2));
  if (n >= 2) {
    std::sort(scratch.begin(), scratch.end());
    const double ideal = 2.0 * std::numbers::pi / n;
    for (int i = 0; i < n; ++i) {
      const double gap = i + 1 < n ? scratch[i + 1] - scratch[i]
                                   : scratch[0] + 2.0 * std::numbers::pi - scratch[i];
      shape.max_gap_error_rad = std::max(shape.max_gap_error_rad, std::abs(gap - ideal));
    }
  }
  return shape;
}

double MinObstacleClearance(std::span<const Obstacle> obstacles, std::span<const PeerState> team) {
  double clearance = std::numeric_limits<double>::infinity();
  for (const PeerState& agent : team) {
    for (const Obstacle& obstacle : obstacles) {
      clearance = std::min(clearance, DistanceToBoundary(obstacle, agent.p_m).distance_m);
    }
  }
  return clearance;
}

void RunMetrics::Add(const NavigationModel& model, double t_s, std::span<const PeerState> team,
                     const Vec2& c_m) {
  last_shape_ = MeasureShape(model.formation, model.agent.charge_C, team, c_m, scratch_);
  min_pair_distance_m_ = std::min(min_pair_distance_m_, last_shape_.min_pair_distance_m);
  min_clearance_m_ = std::min(min_clearance_m_, MinObstacleClearance(model.obstacles, team));
  const bool ok = last_shape_.max_radius_error_m <=
                      tolerance_.radius_fraction * last_shape_.predicted_radius_m &&
                  last_shape_.max_gap_error_rad <= tolerance_.gap_rad;
  if (ok && !in_tolerance_) converged_since_s_ = t_s;
  in_tolerance_ = ok;
  last_team_size_ = static_cast<int>(team.size());
}

TrackingMetrics::TrackingMetrics(const std::vector<int>& robot_ids)
    : robots_(robot_ids.size()), last_mode_(robot_ids.size(), -1) {
  for (size_t i = 0; i < robot_ids.size(); ++i) robots_[i].robot_id = robot_ids[i];
}

void TrackingMetrics::Add(int robot_id, const RobotState& pose, const Reference& ref,
                          const TrackingOutput& out, const RobotParams& limits, double dt_s,
                          bool batch_end) {
  size_t i = 0;
  while (i < robots_.size() && robots_[i].robot_id != robot_id) ++i;
  if (i == robots_.size()) return;
  RobotTrackingStats& r = robots_[i];
  ModeErrorStats& m = r.by_mode[static_cast<size_t>(out.mode)];
  const Eigen::Vector3d e(out.rho_e_m, out.phi_e_rad, out.theta_e_rad);
  ++m.samples;
  m.sum_sq += e.cwiseAbs2();
  m.max_abs = m.max_abs.cwiseMax(e.cwiseAbs());
  const int mode = static_cast<int>(out.mode);
  if (last_mode_[i] >= 0 && last_mode_[i] != mode) ++r.mode_switches;
  last_mode_[i] = mode;
  r.peak_torque_Nm =
      std::max({r.peak_torque_Nm, std::abs(out.torques.left_Nm), std::abs(out.torques.right_Nm)});
  constexpr double kAtLimit = 1.0 - 1e-9;
  if (std::abs(pose.v_mps) >= kAtLimit * limits.max_speed_mps ||
      std::abs(pose.omega_radps) >= kAtLimit * limits.max_turn_rate_radps) {
    r.saturated_s += dt_s;
  }
  if (limits.actuator.kind != ActuatorKind::kUnlimited) {
    const Eigen::Vector2d w = WheelSpeeds(limits, pose.v_mps, pose.omega_radps);
    const double tau[2] = {out.torques.left_Nm, out.torques.right_Nm};
    for (int wheel = 0; wheel < 2; ++wheel) {
      const TorqueBounds b = WheelTorqueBounds(limits.actuator, w[wheel]);
      // At the bound up to a relative 1e-9 (the controller lands on it).
      const double tol_hi = 1e-9 * std::max(1.0, std::abs(b.hi_Nm));
      const double tol_lo = 1e-9 * std::max(1.0, std::abs(b.lo_Nm));
      if (tau[wheel] >= b.hi_Nm - tol_hi || tau[wheel] <= b.lo_Nm + tol_lo) {
        r.torque_saturated_s[static_cast<size_t>(wheel)] += dt_s;
      }
      r.max_torque_excess_Nm =
          std::max({r.max_torque_excess_Nm, tau[wheel] - b.hi_Nm, b.lo_Nm - tau[wheel]});
    }
  }
  r.max_speed_mps = std::max(r.max_speed_mps, std::abs(pose.v_mps));
  r.max_turn_rate_radps = std::max(r.max_turn_rate_radps, std::abs(pose.omega_radps));
  const double position_error = std::hypot(pose.x_m - ref.x_m, pose.y_m - ref.y_m);
  if (batch_end) r.max_batch_end_error_m = std::max(r.max_batch_end_error_m, position_error);
  r.final_position_error_m = position_error;
}

void TrackingMetrics::AddTeam(std::span<const Vec2> positions,
                              std::span<const Obstacle> obstacles) {
  final_positions_.assign(positions.begin(), positions.end());
  for (size_t i = 0; i < positions.size(); ++i) {
    for (size_t j = i + 1; j < positions.size(); ++j) {
      min_distance_m_ = std::min(min_distance_m_, (positions[i] - positions[j]).norm());
    }
    for (const Obstacle& o : obstacles) {
      min_clearance_m_ = std::min(min_clearance_m_, DistanceToBoundary(o, positions[i]).distance_m);
    }
  }
}

}  // namespace formation
