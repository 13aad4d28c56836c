// The O(N) part of the navigation layer: the sums of Eq. 3 over the team,
// for several agents at once. Internal to formation_core (navigation.cpp and
// the benchmarks use it); the laws themselves are in navigation.hpp.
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
#pragma once

#include <cstddef>
#include <span>
#include <string_view>
#include <vector>

#include "formation/types.hpp"

namespace formation {

struct PeerState;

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
/// meaningless). Dispatches once to AVX-512, AVX2 or SSE2 code.
void SumLanes(const TeamColumns& team, const double* px, const double* py, const double* self_id,
              double* sum_x, double* sum_y);

// ---------------------------------------------------------------------------
// Far-field option (RepulsionEvaluation::far_field_m > 0): an APPROXIMATION.
// At the start of a sample, each agent's peers farther than the radius from
// its position p0 are replaced by their field linearised about p0:
//   F(p) ~ F_far(p0) + J_far(p0) (p - p0) + sum over the near peers (exact),
// J = sum (I - 3 d d^T / r^2) / r^3. Both the single-agent step and the team
// step use these lane functions, so they agree bit for bit in this mode too.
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
void ExpandLanes(const TeamColumns& team, const double* p0x, const double* p0y,
                 const double* self_id, double radius2, FarField& far, NearList& near);

/// The approximate sums at (px, py): far-field expansion plus the near peers.
void ApproximateSumLanes(const TeamColumns& team, const FarField& far, const NearList& near,
                         const double* px, const double* py, double* sum_x, double* sum_y);

/// The same sum for one agent, scalar (the definition the lanes reproduce).
Vec2 Sum(std::span<const PeerState> team, int self_id, const Vec2& p_m);

/// Name of the code path the lane functions use ("avx512", "avx2", "sse2",
/// "scalar"); the best one the CPU has unless UseInstructionSet changed it.
const char* InstructionSet();

/// Tests and benchmarks: switches every lane function to one code path
/// ("scalar", "sse2", "avx2", "avx512" or "best"); false if this CPU lacks it.
/// Not thread-safe: call it while nothing steps.
bool UseInstructionSet(std::string_view name);

}  // namespace repulsion
}  // namespace formation
