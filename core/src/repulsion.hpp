// The O(N) part of the navigation layer: the sums of Eq. 3 over the team,
// for several agents at once. Internal to formation_core (it lives in
// core/src, out of the public include path: navigation.cpp and the core's
// own tests use it); the laws themselves are in navigation.hpp.
//
// Exactness. Every agent's sum is accumulated over the peers in the order of
// the exchange (ascending id) with the same IEEE operations as the scalar
// loop of RepulsionForce: d = p - p_i, r2 = d_x^2 + d_y^2, s = r2 sqrt(r2),
// sum += d / s, skipping the agent itself and coincident agents (r2 <= 0).
// The agents are spread over SIMD lanes (one agent per lane), never the
// peers of one agent, so the summation order of each agent is unchanged;
// sqrt, division and the rest are correctly rounded in every instruction
// set and no multiply-add is contracted (-ffp-contract=off). Hence each
// lane gives the bits of the scalar loop whatever the CPU, and a robot_node
// (one agent, scalar) and the simulator (many agents, SIMD) agree.
//
// The code path is an argument of every call (InstructionSet, chosen by the
// program at configuration); nothing here keeps state between calls.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "formation/navigation.hpp"

namespace formation {

namespace repulsion {

/// Agents handled by one call of SumLanes.
inline constexpr int kLanes = 8;

/// The exchange in columns: x, y and robot id (as a double: ids are small
/// integers, so the conversion is exact).
struct TeamColumns {
  std::vector<double> x, y, id;
  void Assign(std::span<const PeerState> team);  ///< reuses the capacity
  std::size_t size() const { return x.size(); }
};

/// For lanes l < kLanes: sum_x[l], sum_y[l] = sum over the peers j of
/// (p_l - p_j) / |p_l - p_j|^3, skipping j when id_j == self_id[l] or
/// |p_l - p_j|^2 <= 0. Unused lanes may hold any value (their results are
/// meaningless). `isa` selects the code (one this CPU lacks: the best it has).
void SumLanes(InstructionSet isa, const TeamColumns& team, const double* px, const double* py,
              const double* self_id, double* sum_x, double* sum_y);

// ---------------------------------------------------------------------------
// Far-field option (RepulsionEvaluation::far_field_m > 0): an APPROXIMATION.
// At the start of a sample, each agent's peers farther than the radius from
// its position p0 are replaced by their field linearised about p0:
//   F(p) ~ F_far(p0) + J_far(p0) (p - p0) + sum over the near peers (exact),
// J = sum (I - 3 d d^T / r^2) / r^3. The team step runs these lane
// functions; the single-agent StepNavigation does the same operations for
// its one agent in the same order, so they agree bit for bit in this mode
// too.
// ---------------------------------------------------------------------------

/// Far-field expansion of the lanes of one group.
struct FarField {
  double p0x[kLanes], p0y[kLanes];               ///< expansion points
  double fx[kLanes], fy[kLanes];                 ///< F_far(p0)
  double jxx[kLanes], kxy[kLanes], jyy[kLanes];  ///< J_far(p0) = [[jxx, -kxy], [-kxy, jyy]]
};

/// Near peers of a group: peer indices (ascending) and, for each, the bit
/// mask of the lanes for which it is near.
struct NearList {
  std::vector<int> index;
  std::vector<unsigned char> lanes;
};

/// Splits the team for the lanes at p0 (radius2 = far_field_m^2) and
/// computes their far-field expansions.
void ExpandLanes(InstructionSet isa, const TeamColumns& team, const double* p0x, const double* p0y,
                 const double* self_id, double radius2, FarField& far, NearList& near);

/// The approximate sums at (px, py): far-field expansion plus the near peers.
void ApproximateSumLanes(InstructionSet isa, const TeamColumns& team, const FarField& far,
                         const NearList& near, const double* px, const double* py, double* sum_x,
                         double* sum_y);

}  // namespace repulsion
}  // namespace formation
