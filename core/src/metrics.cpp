#include "formation/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace formation {

double WorstOf(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::numeric_limits<double>::infinity();
  return std::max(a, b);
}

namespace {

bool IsFinite(const Vec2& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y());
}

}  // namespace

FormationShape MeasureShape(double predicted_radius_m, std::span<const PeerState> team,
                            const Vec2& c_m, std::vector<double>& scratch) {
  FormationShape shape;
  const int n = static_cast<int>(team.size());
  shape.predicted_radius_m = predicted_radius_m;
  scratch.clear();
  // Closest pair by squared distance, one square root at the end: sqrt is
  // correctly rounded and monotonic, so sqrt(min d^2) == min sqrt(d^2), the
  // same bits as taking the norm of every pair.
  double min_d2 = std::numeric_limits<double>::infinity();
  bool finite = true;  // a diverged state (inf, NaN) is never a formation
  for (int i = 0; i < n; ++i) {
    const Vec2 d = team[i].p_m - c_m;
    finite = finite && std::isfinite(d.x()) && std::isfinite(d.y());
    shape.max_radius_error_m =
        WorstOf(shape.max_radius_error_m, std::abs(d.norm() - shape.predicted_radius_m));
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
      shape.max_gap_error_rad = WorstOf(shape.max_gap_error_rad, std::abs(gap - ideal));
    }
  }
  // std::max drops a NaN operand: without this a NaN team measured as a
  // perfect polygon and counted as converged.
  if (!finite) {
    shape.max_radius_error_m = std::numeric_limits<double>::infinity();
    shape.max_gap_error_rad = std::numeric_limits<double>::infinity();
  }
  return shape;
}

FormationShape MeasureShape(const FormationParams& formation, double charge_C,
                            std::span<const PeerState> team, const Vec2& c_m,
                            std::vector<double>& scratch) {
  return MeasureShape(EquilibriumRadius(formation, charge_C, static_cast<int>(team.size())), team,
                      c_m, scratch);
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

const char* EndStateName(EndStateKind kind) {
  switch (kind) {
    case EndStateKind::kPolygon:
      return "polygon";
    case EndStateKind::kCentreTrapped:
      return "centre_trapped";
    case EndStateKind::kOtherEquilibrium:
      return "other_equilibrium";
    case EndStateKind::kNotConverged:
      return "not_converged";
    case EndStateKind::kStraggler:
      return "straggler";
  }
  return "?";
}

namespace {

/// Radius and angular-gap errors of the agents `ring` (indices into team)
/// about c_m against a regular ring of radius `radius_m`.
void MeasureRing(std::span<const PeerState> team, const std::vector<int>& ring, const Vec2& c_m,
                 double radius_m, EndState& out) {
  std::vector<double> angles;
  angles.reserve(ring.size());
  for (int k : ring) {
    const Vec2 d = team[k].p_m - c_m;
    out.max_ring_radius_error_m =
        WorstOf(out.max_ring_radius_error_m, std::abs(d.norm() - radius_m));
    angles.push_back(std::atan2(d.y(), d.x()));
  }
  const int m = static_cast<int>(angles.size());
  if (m < 2) return;
  std::sort(angles.begin(), angles.end());
  const double ideal = 2.0 * std::numbers::pi / m;
  for (int i = 0; i < m; ++i) {
    const double gap =
        i + 1 < m ? angles[i + 1] - angles[i] : angles[0] + 2.0 * std::numbers::pi - angles[i];
    out.max_ring_gap_error_rad = WorstOf(out.max_ring_gap_error_rad, std::abs(gap - ideal));
  }
}

}  // namespace

EndState ClassifyEndState(const FormationParams& formation, double charge_C,
                          std::span<const PeerState> team, const Vec2& c_m, const Vec2& v_c_mps,
                          const EndStateTolerance& tolerance) {
  EndState state;
  const int n = static_cast<int>(team.size());
  const double alpha = formation.alpha_m;
  std::vector<int> at_centre, ring;
  // A diverged state (inf or NaN anywhere) is never an equilibrium: every
  // measure is +inf and the team has not converged.
  bool finite = IsFinite(c_m) && IsFinite(v_c_mps);
  for (const PeerState& p : team) finite = finite && IsFinite(p.p_m) && IsFinite(p.v_mps);
  if (!finite) {
    const double inf = std::numeric_limits<double>::infinity();
    state.ring_size = n;
    state.predicted_ring_radius_m = RingEquilibriumRadius(formation, charge_C, n, 0);
    state.max_ring_radius_error_m = inf;
    state.max_ring_gap_error_rad = inf;
    state.max_relative_speed_mps = inf;
    state.kind = EndStateKind::kNotConverged;
    return state;
  }
  for (int k = 0; k < n; ++k) {
    state.max_relative_speed_mps =
        WorstOf(state.max_relative_speed_mps, (team[k].v_mps - v_c_mps).norm());
    ((team[k].p_m - c_m).norm() <= tolerance.centre_fraction * alpha ? at_centre : ring)
        .push_back(k);
  }
  const bool at_rest =
      n > 0 && state.max_relative_speed_mps <= tolerance.rest_speed_fraction * alpha;
  // A centre-trapped team needs exactly one agent at the centre and a ring
  // of at least two (a regular ring's repulsion on the centre vanishes only
  // then); otherwise the whole team is measured as one ring.
  const bool trapped_shape = at_centre.size() == 1 && ring.size() >= 2;
  if (!trapped_shape) {
    ring.resize(n);
    for (int k = 0; k < n; ++k) ring[k] = k;
  }
  state.ring_size = static_cast<int>(ring.size());
  state.predicted_ring_radius_m =
      RingEquilibriumRadius(formation, charge_C, state.ring_size, trapped_shape ? 1 : 0);
  MeasureRing(team, ring, c_m, state.predicted_ring_radius_m, state);
  const bool regular =
      state.max_ring_radius_error_m <= tolerance.radius_fraction * state.predicted_ring_radius_m &&
      state.max_ring_gap_error_rad <= tolerance.gap_rad;
  if (at_rest && regular && trapped_shape) {
    state.kind = EndStateKind::kCentreTrapped;
    state.trapped_robots.push_back(team[at_centre.front()].robot_id);
  } else if (at_rest && regular) {
    state.kind = EndStateKind::kPolygon;
  } else if (at_rest) {
    state.kind = EndStateKind::kOtherEquilibrium;
  } else {
    state.kind = EndStateKind::kNotConverged;
  }
  return state;
}

EndState ClassifyTeamEndState(const FormationParams& formation, double charge_C,
                              std::span<const Obstacle> obstacles, std::span<const PeerState> team,
                              const Vec2& c_m, const Vec2& v_c_mps,
                              const EndStateTolerance& tolerance) {
  EndState state = ClassifyEndState(formation, charge_C, team, c_m, v_c_mps, tolerance);
  if (state.kind == EndStateKind::kPolygon || state.kind == EndStateKind::kCentreTrapped ||
      !std::isfinite(state.max_relative_speed_mps) || team.size() < 3) {
    return state;
  }
  const double r_star = EquilibriumRadius(formation, charge_C, static_cast<int>(team.size()));
  int detached = 0, straggler = -1;
  for (size_t k = 0; k < team.size(); ++k) {
    double nearest_m = std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < team.size(); ++j) {
      if (j != k) nearest_m = std::min(nearest_m, (team[j].p_m - team[k].p_m).norm());
    }
    if (nearest_m > tolerance.detach_factor * r_star) {
      ++detached;
      straggler = static_cast<int>(k);
    }
  }
  if (detached != 1) return state;
  for (const Obstacle& o : obstacles) {
    const double d = DistanceToBoundary(o, team[static_cast<size_t>(straggler)].p_m).distance_m;
    if (std::abs(d - o.influence_m) <= tolerance.zone_edge_fraction * o.influence_m) {
      state.kind = EndStateKind::kStraggler;
      state.straggler_robots.push_back(team[static_cast<size_t>(straggler)].robot_id);
      return state;
    }
  }
  return state;
}

void RunMetrics::Add(const NavigationModel& model, double t_s, std::span<const PeerState> team,
                     const Vec2& c_m) {
  const FormationParams& f = model.formation;
  const int n = static_cast<int>(team.size());
  if (n != radius_n_agents_ || model.agent.charge_C != radius_charge_C_ ||
      f.alpha_m != radius_formation_.alpha_m || f.k_sk != radius_formation_.k_sk ||
      f.k_r != radius_formation_.k_r) {
    radius_formation_ = f;
    radius_charge_C_ = model.agent.charge_C;
    radius_n_agents_ = n;
    radius_m_ = EquilibriumRadius(f, model.agent.charge_C, n);
  }
  last_shape_ = MeasureShape(radius_m_, team, c_m, scratch_);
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
  for (int k = 0; k < 3; ++k) m.max_abs[k] = WorstOf(m.max_abs[k], std::abs(e[k]));
  const int mode = static_cast<int>(out.mode);
  if (last_mode_[i] >= 0 && last_mode_[i] != mode) ++r.mode_switches;
  last_mode_[i] = mode;
  r.peak_torque_Nm = WorstOf(
      r.peak_torque_Nm, WorstOf(std::abs(out.torques.left_Nm), std::abs(out.torques.right_Nm)));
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
          WorstOf(r.max_torque_excess_Nm, WorstOf(tau[wheel] - b.hi_Nm, b.lo_Nm - tau[wheel]));
    }
  }
  r.max_speed_mps = WorstOf(r.max_speed_mps, std::abs(pose.v_mps));
  r.max_turn_rate_radps = WorstOf(r.max_turn_rate_radps, std::abs(pose.omega_radps));
  const double position_error = std::hypot(pose.x_m - ref.x_m, pose.y_m - ref.y_m);
  if (batch_end) r.max_batch_end_error_m = WorstOf(r.max_batch_end_error_m, position_error);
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
