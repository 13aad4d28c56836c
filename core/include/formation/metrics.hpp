// Measures of a formation: the properties the paper's figures show and the
// tests check (regular polygon of the predicted radius, clearances).
#pragma once

#include <limits>
#include <span>
#include <vector>

#include "formation/navigation.hpp"

namespace formation {

/// Geometry of the active agents about the centre at one instant.
struct FormationShape {
  double predicted_radius_m = 0.0;    ///< r* for the number of agents (force balance)
  double max_radius_error_m = 0.0;    ///< max_k | |p_k - c| - r* |
  double max_gap_error_rad = 0.0;     ///< max over neighbours of |gap - 2 pi / N|
  double min_pair_distance_m = std::numeric_limits<double>::infinity();
};

/// Measures the shape of `team` about centre c_m. `scratch` is reused to
/// avoid allocation.
FormationShape MeasureShape(const FormationParams& formation, double charge_C,
                            std::span<const PeerState> team, const Vec2& c_m,
                            std::vector<double>& scratch);

/// Signed distance of the closest agent to any obstacle boundary (< 0: inside).
double MinObstacleClearance(std::span<const Obstacle> obstacles, std::span<const PeerState> team);

/// Tolerances that define "the formation has converged".
struct ConvergenceTolerance {
  double radius_fraction = 0.05;    ///< |r - r*| <= fraction * r*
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
  double min_pair_distance_m_ = std::numeric_limits<double>::infinity();
  double min_clearance_m_ = std::numeric_limits<double>::infinity();
  bool in_tolerance_ = false;
  double converged_since_s_ = 0.0;
  int last_team_size_ = -1;
  FormationShape last_shape_;
};

}  // namespace formation
