#include "formation/centre_law.hpp"

#include <cmath>

namespace formation {

Vec2 DesiredCentreForce(const CentreLaw& law, const CentreState& centre) {
  switch (law.kind) {
    case CentreLawKind::kNone:
      return Vec2::Zero();
    case CentreLawKind::kConstant:
      return law.force_N;
    case CentreLawKind::kSinusoidal:
      // Paper Section III.C: f_x = const, f_y = A sin(x_cv / L).
      return Vec2(law.force_N.x(), law.amplitude_N * std::sin(centre.p_m.x() / law.length_m));
    case CentreLawKind::kWaypoints: {
      if (law.waypoints_m.empty()) return Vec2::Zero();
      const int last = static_cast<int>(law.waypoints_m.size()) - 1;
      const int i = centre.waypoint_index < last ? centre.waypoint_index : last;
      // Proportional pull towards the current waypoint, bounded in norm. The
      // point mass's own damping (B + k_d) makes the cruise speed
      // max_force / (B + k_d) and stops it at the last waypoint.
      Vec2 f = law.waypoint_gain_Npm * (law.waypoints_m[static_cast<size_t>(i)] - centre.p_m);
      const double norm = f.norm();
      if (norm > law.max_force_N) f *= law.max_force_N / norm;
      return f;
    }
  }
  return Vec2::Zero();
}

void AdvanceWaypoint(const CentreLaw& law, CentreState& centre) {
  if (law.kind != CentreLawKind::kWaypoints) return;
  const int last = static_cast<int>(law.waypoints_m.size()) - 1;
  while (centre.waypoint_index < last &&
         (law.waypoints_m[static_cast<size_t>(centre.waypoint_index)] - centre.p_m).norm() <=
             law.waypoint_tolerance_m) {
    ++centre.waypoint_index;
  }
}

}  // namespace formation
