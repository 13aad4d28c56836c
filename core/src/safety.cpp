#include "formation/safety.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace formation {

namespace {

/// g . u >= b up to rounding: a candidate built on a constraint line from
/// u_nom satisfies it with equality only up to a few ulps of the terms
/// involved, u_nom's among them (the projection cancels it).
bool Satisfies(const HalfPlane& c, const Vec2& u, double u_nom_norm) {
  const double scale = c.g.norm() * (u.norm() + u_nom_norm) + std::abs(c.b);
  return c.g.dot(u) >= c.b - 1e-12 * scale;
}

bool SatisfiesAll(std::span<const HalfPlane> constraints, const Vec2& u, double u_nom_norm) {
  for (const HalfPlane& c : constraints) {
    if (!Satisfies(c, u, u_nom_norm)) return false;
  }
  return true;
}

}  // namespace

SafeInput MinimallyModifiedInput(const Vec2& u_nom, std::span<const HalfPlane> constraints,
                                 const Vec2& fallback) {
  // Exactly as it came when nothing is violated (no tolerance here: the
  // tolerance only admits the solver's own candidates).
  bool all_hold = true;
  for (const HalfPlane& c : constraints) all_hold = all_hold && c.g.dot(u_nom) >= c.b;
  if (all_hold) return {u_nom, SafetyStatus::kUnchanged};

  double best = std::numeric_limits<double>::infinity();
  Vec2 best_u = fallback;
  const double u_nom_norm = u_nom.norm();
  auto consider = [&](const Vec2& u) {
    const double d = (u - u_nom).squaredNorm();
    if (d < best && SatisfiesAll(constraints, u, u_nom_norm)) {
      best = d;
      best_u = u;
    }
  };
  // Candidates on one constraint line: the projection of u_nom onto it.
  for (const HalfPlane& c : constraints) {
    const double gg = c.g.squaredNorm();
    if (!(gg > 0.0)) continue;
    const double excess = c.b - c.g.dot(u_nom);
    if (excess <= 0.0) continue;  // not violated: its line is not the nearest active set alone
    consider(u_nom + (excess / gg) * c.g);
  }
  // Candidates at the intersection of two lines (both active).
  for (size_t i = 0; i < constraints.size(); ++i) {
    for (size_t j = i + 1; j < constraints.size(); ++j) {
      const HalfPlane& a = constraints[i];
      const HalfPlane& b = constraints[j];
      const double det = Cross(a.g, b.g);
      if (!(std::abs(det) > 1e-12 * a.g.norm() * b.g.norm())) continue;  // parallel
      // Solve a.g . u = a.b, b.g . u = b.b by Cramer's rule.
      const Vec2 u((a.b * b.g.y() - b.b * a.g.y()) / det, (a.g.x() * b.b - b.g.x() * a.b) / det);
      consider(u);
    }
  }
  if (best == std::numeric_limits<double>::infinity()) {
    return {fallback, SafetyStatus::kInfeasible};
  }
  return {best_u, SafetyStatus::kModified};
}

BarrierValue PairBarrier(const SafetyParams& params, const Vec2& p_m, const Vec2& v_mps,
                         const Vec2& peer_p_m, const Vec2& peer_v_mps) {
  const Vec2 dp = p_m - peer_p_m;
  const Vec2 dv = v_mps - peer_v_mps;
  const double d = dp.norm();
  BarrierValue b;
  b.gradient = dp / d;
  b.h_m = d - (2.0 * params.radius_m + params.margin_m);
  b.h_dot_mps = b.gradient.dot(dv);
  // d'' = n . (a - a_peer) + (|dv|^2 - (n . dv)^2) / d.
  b.curvature_mps2 = std::max(dv.squaredNorm() - b.h_dot_mps * b.h_dot_mps, 0.0) / d;
  return b;
}

BarrierValue ObstacleBarrier(const SafetyParams& params, const Obstacle& obstacle, const Vec2& p_m,
                             const Vec2& v_mps) {
  const BoundaryDistance bd = DistanceToBoundary(obstacle, p_m);
  BarrierValue b;
  b.gradient = bd.normal;
  b.h_m = bd.distance_m - (params.radius_m + params.margin_m);
  b.h_dot_mps = bd.normal.dot(v_mps);
  // The distance's level sets are straight along a rectangle's face and
  // inside it (no curvature term), circles about a corner (radius: the
  // distance) and about a circle's centre (radius: distance + R).
  double radius = std::numeric_limits<double>::infinity();
  if (obstacle.shape == ObstacleShape::kCircle) {
    radius = bd.distance_m + obstacle.radius_m;
  } else {
    const Vec2 d = p_m - obstacle.centre_m;
    if (std::abs(d.x()) > obstacle.half_extent_m.x() &&
        std::abs(d.y()) > obstacle.half_extent_m.y()) {
      radius = bd.distance_m;
    }
  }
  if (radius > 0.0 && std::isfinite(radius)) {
    b.curvature_mps2 = std::max(v_mps.squaredNorm() - b.h_dot_mps * b.h_dot_mps, 0.0) / radius;
  }
  return b;
}

HalfPlane BarrierConstraint(const SafetyParams& params, const BarrierValue& barrier, double share) {
  const double g = params.gamma_per_s;
  return {barrier.gradient,
          -share * (barrier.curvature_mps2 + 2.0 * g * barrier.h_dot_mps + g * g * barrier.h_m)};
}

SafeInput SafeAcceleration(const NavigationModel& model, int self_id, const Vec2& p_m,
                           const Vec2& v_mps, std::span<const PeerState> team,
                           const Vec2& a_nom_mps2) {
  const SafetyParams& params = model.safety;
  std::array<HalfPlane, kMaxSafetyConstraints> constraints;
  size_t m = 0;
  for (const PeerState& peer : team) {
    if (peer.robot_id == self_id || m >= constraints.size()) continue;
    if (!((p_m - peer.p_m).squaredNorm() > 0.0)) continue;  // no direction
    constraints[m++] =
        BarrierConstraint(params, PairBarrier(params, p_m, v_mps, peer.p_m, peer.v_mps), 0.5);
  }
  for (const Obstacle& obstacle : model.obstacles) {
    if (m >= constraints.size()) break;
    constraints[m++] =
        BarrierConstraint(params, ObstacleBarrier(params, obstacle, p_m, v_mps), 1.0);
  }
  // Braking: Eq. 1 with zero force, the agent's own damping.
  const Vec2 brake = PointMassAcceleration(model.agent, Vec2::Zero(), v_mps);
  return MinimallyModifiedInput(a_nom_mps2, std::span<const HalfPlane>(constraints.data(), m),
                                brake);
}

}  // namespace formation
