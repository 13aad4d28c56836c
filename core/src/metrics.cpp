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
  for (int i = 0; i < n; ++i) {
    const Vec2 d = team[i].p_m - c_m;
    shape.max_radius_error_m =
        std::max(shape.max_radius_error_m, std::abs(d.norm() - shape.predicted_radius_m));
    scratch.push_back(std::atan2(d.y(), d.x()));
    for (int j = i + 1; j < n; ++j) {
      shape.min_pair_distance_m =
          std::min(shape.min_pair_distance_m, (team[i].p_m - team[j].p_m).norm());
    }
  }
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
  const bool ok =
      last_shape_.max_radius_error_m <=
          tolerance_.radius_fraction * last_shape_.predicted_radius_m &&
      last_shape_.max_gap_error_rad <= tolerance_.gap_rad;
  if (ok && !in_tolerance_) converged_since_s_ = t_s;
  in_tolerance_ = ok;
  last_team_size_ = static_cast<int>(team.size());
}

}  // namespace formation
