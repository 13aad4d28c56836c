// Obstacles of the environment and the geometry the avoidance law needs
// (paper Section III.D; docs/model.md#eq-5-obstacle-avoidance).
#pragma once

#include "formation/types.hpp"

namespace formation {

enum class ObstacleShape : std::uint8_t { kRectangle = 0, kCircle = 1 };

/// A static obstacle. Validated by the scenario loader (positive sizes).
struct Obstacle {
  int id = 0;  ///< unique id within the scenario
  ObstacleShape shape = ObstacleShape::kRectangle;
  Vec2 centre_m = Vec2::Zero();         ///< centre of the obstacle [m]
  Vec2 half_extent_m = Vec2(1.0, 1.0);  ///< rectangle half side lengths (axis aligned) [m]
  double radius_m = 1.0;                ///< circle radius [m]
  double influence_m = 1.0;  ///< r_a: width of the influence zone beyond the boundary [m]
};

/// Nearest boundary point and signed distance of a point to an obstacle.
struct BoundaryDistance {
  double distance_m = 0.0;      ///< signed: > 0 outside, < 0 inside [m]
  Vec2 normal = Vec2::UnitX();  ///< outward unit normal at the nearest boundary point
};

/// Distance from p_m to the obstacle's boundary (r_k is the distance to the
/// boundary, not to the centre: docs/model.md#eq-5-obstacle-avoidance) with
/// the outward normal.
BoundaryDistance DistanceToBoundary(const Obstacle& obstacle, const Vec2& p_m);

/// True when p_m lies strictly inside the obstacle.
inline bool IsInside(const Obstacle& obstacle, const Vec2& p_m) {
  return DistanceToBoundary(obstacle, p_m).distance_m < 0.0;
}

}  // namespace formation
