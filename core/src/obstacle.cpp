#include "formation/obstacle.hpp"

#include <algorithm>
#include <cmath>

namespace formation {

BoundaryDistance DistanceToBoundary(const Obstacle& obstacle, const Vec2& p_m) {
  const Vec2 d = p_m - obstacle.centre_m;
  BoundaryDistance out;
  if (obstacle.shape == ObstacleShape::kCircle) {
    const double r = d.norm();
    out.distance_m = r - obstacle.radius_m;
    out.normal = r > 0.0 ? Vec2(d / r) : Vec2(Vec2::UnitX());
    return out;
  }
  // Axis-aligned rectangle: q is the excess over the half extents per axis.
  const Vec2 h = obstacle.half_extent_m;
  const Vec2 q(std::abs(d.x()) - h.x(), std::abs(d.y()) - h.y());
  const Vec2 sign(d.x() >= 0.0 ? 1.0 : -1.0, d.y() >= 0.0 ? 1.0 : -1.0);
  if (q.x() > 0.0 || q.y() > 0.0) {
    // Outside: the nearest point is on a face or at a corner.
    const Vec2 excess(std::max(q.x(), 0.0), std::max(q.y(), 0.0));
    const double r = excess.norm();
    out.distance_m = r;
    out.normal = Vec2(sign.x() * excess.x() / r, sign.y() * excess.y() / r);
    return out;
  }
  // Inside: the nearest face is the one with the largest (least negative) excess.
  if (q.x() > q.y()) {
    out.distance_m = q.x();
    out.normal = Vec2(sign.x(), 0.0);
  } else {
    out.distance_m = q.y();
    out.normal = Vec2(0.0, sign.y());
  }
  return out;
}

}  // namespace formation
