// Barrier-certificate safety layer (docs/safety.md): the acceleration a
// navigation agent commands is replaced by the nearest acceleration that
// keeps the agent's control barrier functions decreasing no faster than
// the barrier rate allows. NOT the paper; off unless a scenario sets
// `safety.barrier`. Plain functions of (parameters, state), no allocation.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "formation/navigation.hpp"

namespace formation {

/// A linear constraint g . u >= b on a 2-D input u.
struct HalfPlane {
  Vec2 g = Vec2::UnitX();  ///< normal of the constraint [-] (any length > 0)
  double b = 0.0;          ///< bound [units of g . u]
};

/// What the layer did to one input.
enum class SafetyStatus : std::uint8_t {
  kUnchanged = 0,   ///< every constraint held: the input is returned as it came, bit for bit
  kModified = 1,    ///< the nearest input that satisfies every constraint
  kInfeasible = 2,  ///< no input satisfies all constraints: the fallback was returned
};

struct SafeInput {
  Vec2 u = Vec2::Zero();
  SafetyStatus status = SafetyStatus::kUnchanged;
};

/// argmin |u - u_nom|^2 subject to g_k . u >= b_k for every constraint, solved
/// exactly for a 2-D input: the minimiser is u_nom itself, the projection of
/// u_nom onto one constraint line, or the intersection of two, so every such
/// candidate is tried and the nearest one that satisfies all constraints
/// (within a relative tolerance of 1e-12) is returned. If u_nom satisfies
/// them all it is returned unchanged. If no candidate does, the constraints
/// have no common point and `fallback` is returned with kInfeasible.
/// O(m^3) in the number m of constraints, meant for a few dozen.
SafeInput MinimallyModifiedInput(const Vec2& u_nom, std::span<const HalfPlane> constraints,
                                 const Vec2& fallback);

/// One barrier h of an agent at one instant, with its first two time
/// derivatives split as h'' = grad . a + curvature (docs/safety.md).
struct BarrierValue {
  double h_m = 0.0;               ///< h: distance beyond the required clearance [m]
  double h_dot_mps = 0.0;         ///< h' [m/s]
  Vec2 gradient = Vec2::UnitX();  ///< dh/dp: unit vector [-]
  /// The part of h'' that does not depend on the agent's acceleration
  /// (the distance function's curvature times the tangential speed^2) [m/s^2]
  double curvature_mps2 = 0.0;
};

/// Barrier of the pair (agent at p, v; peer at p_peer, v_peer): h = |p -
/// p_peer| - (2 radius + margin). Undefined for coincident positions.
BarrierValue PairBarrier(const SafetyParams& params, const Vec2& p_m, const Vec2& v_mps,
                         const Vec2& peer_p_m, const Vec2& peer_v_mps);

/// Barrier of an agent and an obstacle: h = signed distance to the boundary
/// - (radius + margin).
BarrierValue ObstacleBarrier(const SafetyParams& params, const Obstacle& obstacle, const Vec2& p_m,
                             const Vec2& v_mps);

/// The second-order barrier condition for a barrier of relative degree two:
/// with psi = h' + gamma h, psi' >= -gamma psi, i.e.
///   grad . a >= -(curvature + 2 gamma h' + gamma^2 h) * share,
/// share = 1 for an obstacle (the agent alone answers for it) and 1/2 for a
/// pair (each agent of the pair takes half, the reciprocal split).
HalfPlane BarrierConstraint(const SafetyParams& params, const BarrierValue& barrier, double share);

/// Most constraints one agent can have: peers plus obstacles.
inline constexpr int kMaxSafetyConstraints = 64;
/// Largest team the layer accepts (kMaxSafetyConstraints - kMaxObstacles peers, plus self).
inline constexpr int kMaxSafetyTeam = kMaxSafetyConstraints - kMaxObstacles + 1;

/// The safety layer on one agent's acceleration: the constraints of every
/// peer in `team` (held states of the exchange; self_id and a peer at the
/// agent's own position are skipped) and of every obstacle, then
/// MinimallyModifiedInput with the nominal acceleration a_nom. The fallback,
/// when the constraints contradict each other, is braking: the acceleration
/// of Eq. 1 with zero force, -(B + k_d) v / M. Teams larger than
/// kMaxSafetyTeam are refused by the scenario loader (only the first
/// kMaxSafetyConstraints constraints would be kept).
SafeInput SafeAcceleration(const NavigationModel& model, int self_id, const Vec2& p_m,
                           const Vec2& v_mps, std::span<const PeerState> team,
                           const Vec2& a_nom_mps2);

}  // namespace formation
