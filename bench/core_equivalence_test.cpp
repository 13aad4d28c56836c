// The speed-ups of docs/benchmarks.md must not change a single bit (the fast
// number formatter's test is tests/unit/test_number_format.cpp):
//   - StepTeam (all agents at once, SIMD lanes) gives every agent exactly the
//     state StepNavigation (one agent, what a robot_node runs) gives it, on
//     every instruction set, with and without the far-field option;
//   - the far-field option is close to the exact sums (its error is small).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <optional>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "formation/navigation.hpp"
#include "formation/team.hpp"
#include "formation_io/run_directory.hpp"
#include "formation_io/scenario_file.hpp"
#include "repulsion.hpp"  // the core's internal lane functions (core/src)

namespace formation {
namespace {

// ---------------------------------------------------------------------------
// Team step == single-agent step, bit for bit.
// ---------------------------------------------------------------------------

/// A navigation scenario with n robots scattered around a moving centre,
/// an obstacle in the way, a speed limit, a waypoint law and two faults.
Scenario MakeScenario(int n, double far_field_m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  std::ostringstream y;
  y << "name: eq\nkind: navigation\nduration_s: 4.0\nsample_time_s: 0.01\nsubsteps: 5\n"
    << "formation: {alpha_m: 2.0, far_field_m: " << far_field_m << "}\n"
    << "agent: {max_speed_mps: 3.0}\n"
    << "centre: {position_m: [0.0, 0.0], law: {kind: waypoints, waypoints_m: [[6.0, 0.0], [6.0, "
       "6.0]], "
       "max_force_N: 8.0}}\n"
    << "obstacles:\n  - {id: 4, shape: rectangle, centre_m: [5.0, 1.5], half_extent_m: [0.5, 0.5], "
       "influence_m: 1.5}\n"
    << "  - {id: 9, shape: circle, centre_m: [-1.0, 5.5], radius_m: 0.5, influence_m: 1.0}\n"
    << "robots:\n";
  for (int i = 0; i < n; ++i) {
    // ids not contiguous, positions random (never inside an obstacle).
    double px, py;
    do {
      px = u(rng);
      py = u(rng);
    } while (std::abs(px - 5.0) < 0.6 && std::abs(py - 1.5) < 0.6);
    y << "  - {id: " << 3 * i + 2 << ", position_m: [" << px << ", " << py << "]}\n";
  }
  if (n >= 3)
    y << "faults:\n  - {robot_id: 2, time_s: 1.0}\n  - {robot_id: " << 3 * (n - 1) + 2
      << ", time_s: 2.5}\n";
  return io::ParseScenario(y.str(), "eq.yaml");
}

bool SameBits(const Vec2& a, const Vec2& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * 2) == 0;
}

/// The peer sum of Eq. 3 (RepulsionForce with unit gain and charge: the
/// products with 1 are exact).
Vec2 PeerSum(std::span<const PeerState> team, int self_id, const Vec2& p_m) {
  FormationParams unit;
  unit.k_r = 1.0;
  return RepulsionForce(unit, 1.0, self_id, p_m, team);
}

/// Runs the team with StepTeam and, side by side, each robot with
/// StepNavigation on the same exchange; every state must match bit for bit.
void ExpectTeamEqualsSingles(const Scenario& s) {
  TeamState team = MakeTeamState(s);
  TeamState single = MakeTeamState(s);
  std::vector<TeamEvent> events;
  const long long steps = s.StepCount();
  for (long long k = 0; k < steps; ++k) {
    StepTeam(s, team, events);
    // Reference: the same faults, then one StepNavigation per robot.
    for (const FaultSpec& f : s.faults) {
      if (FaultStep(f, s.navigation.sample_time_s) != single.step) continue;
      for (TeamMember& m : single.members) {
        if (m.robot_id == f.robot_id) m.active = false;
      }
      PublishExchange(single);
    }
    for (TeamMember& m : single.members) {
      if (m.active) StepNavigation(s.navigation, m.robot_id, single.exchange, m.agent, m.centre);
    }
    ++single.step;
    PublishExchange(single);
    for (size_t i = 0; i < team.members.size(); ++i) {
      const TeamMember &a = team.members[i], &b = single.members[i];
      ASSERT_EQ(a.active, b.active);
      ASSERT_TRUE(SameBits(a.agent.p_m, b.agent.p_m) && SameBits(a.agent.v_mps, b.agent.v_mps) &&
                  SameBits(a.centre.p_m, b.centre.p_m) && SameBits(a.centre.v_mps, b.centre.v_mps))
          << "robot " << a.robot_id << " differs at step " << k << " ("
          << InstructionSetName(s.navigation.repulsion.instruction_set) << ", far_field "
          << s.navigation.repulsion.far_field_m << ")";
      for (size_t j = 0; j < s.navigation.obstacles.size(); ++j) {
        ASSERT_EQ(a.agent.contacts[j].phase, b.agent.contacts[j].phase);
      }
    }
  }
}

class EveryInstructionSet : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override {
    const std::optional<InstructionSet> isa = ParseInstructionSet(GetParam());
    if (!isa) GTEST_SKIP() << GetParam() << " not on this CPU";
    isa_ = *isa;
  }
  /// The scenario, its team step on this instruction set.
  Scenario On(Scenario s) const {
    s.navigation.repulsion.instruction_set = isa_;
    return s;
  }
  InstructionSet isa_ = InstructionSet::kScalar;
};

TEST_P(EveryInstructionSet, TeamStepEqualsSingleAgentSteps) {
  for (int n : {2, 3, 5, 8, 9, 17, 40}) ExpectTeamEqualsSingles(On(MakeScenario(n, 0.0, 7u + n)));
}

TEST_P(EveryInstructionSet, TeamStepEqualsSingleAgentStepsWithFarField) {
  for (int n : {2, 9, 40}) ExpectTeamEqualsSingles(On(MakeScenario(n, 1.5, 11u + n)));
}

INSTANTIATE_TEST_SUITE_P(Isa, EveryInstructionSet,
                         ::testing::Values("scalar", "sse2", "avx2", "avx512"),
                         [](const auto& info) { return std::string(info.param); });

TEST(InstructionSets, AllGiveTheSameLaneSums) {
  // Random agents against a random team (with coincident and self entries).
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::vector<PeerState> team;
  for (int j = 0; j < 300; ++j) team.push_back({j, Vec2(u(rng), u(rng)), Vec2::Zero()});
  team[7].p_m = team[3].p_m;  // coincident peers
  repulsion::TeamColumns columns;
  columns.Assign(team);
  double px[8], py[8], id[8];
  for (int l = 0; l < 8; ++l) {
    const int self = l * 37 % 300;
    px[l] = l == 2 ? team[3].p_m.x() : team[self].p_m.x() + 1e-3 * l;
    py[l] = l == 2 ? team[3].p_m.y() : team[self].p_m.y();
    id[l] = self;
  }
  std::vector<std::vector<double>> results;
  for (const char* name : {"scalar", "sse2", "avx2", "avx512"}) {
    const std::optional<InstructionSet> isa = ParseInstructionSet(name);
    if (!isa) continue;
    double sx[8], sy[8];
    repulsion::SumLanes(*isa, columns, px, py, id, sx, sy);
    results.push_back(std::vector<double>(sx, sx + 8));
    results.back().insert(results.back().end(), sy, sy + 8);
    for (int l = 0; l < 8; ++l) {
      const Vec2 ref = PeerSum(team, static_cast<int>(id[l]), Vec2(px[l], py[l]));
      EXPECT_TRUE(SameBits(ref, Vec2(sx[l], sy[l]))) << name << " lane " << l;
    }
  }
  for (const auto& r : results)
    EXPECT_EQ(std::memcmp(r.data(), results[0].data(), 16 * sizeof(double)), 0);
}

// ---------------------------------------------------------------------------
// The far-field option approximates the exact sums closely.
// ---------------------------------------------------------------------------

TEST(FarField, IsCloseToTheExactSum) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  std::vector<PeerState> team;
  for (int j = 0; j < 400; ++j) team.push_back({j, Vec2(u(rng), u(rng)), Vec2::Zero()});
  repulsion::TeamColumns columns;
  columns.Assign(team);
  repulsion::FarField far;
  repulsion::NearList near;
  double p0x[8], p0y[8], id[8];
  for (int l = 0; l < 8; ++l) {
    id[l] = l * 50;
    p0x[l] = team[l * 50].p_m.x();
    p0y[l] = team[l * 50].p_m.y();
  }
  const double radius = 2.0;
  const InstructionSet isa = BestInstructionSet();
  repulsion::ExpandLanes(isa, columns, p0x, p0y, id, radius * radius, far, near);
  // Displace by 1.5 cm (a fast agent over a sample): error relative to the
  // far-field magnitude ~ (delta / radius)^2.
  double px[8], py[8], sx[8], sy[8];
  for (int l = 0; l < 8; ++l) {
    px[l] = p0x[l] + 0.015 * std::cos(l);
    py[l] = p0y[l] + 0.015 * std::sin(l);
  }
  repulsion::ApproximateSumLanes(isa, columns, far, near, px, py, sx, sy);
  for (int l = 0; l < 8; ++l) {
    const Vec2 exact = PeerSum(team, static_cast<int>(id[l]), Vec2(px[l], py[l]));
    const double far_scale = std::hypot(far.fx[l], far.fy[l]) + 1.0;
    EXPECT_LT((exact - Vec2(sx[l], sy[l])).norm(), 1e-3 * far_scale) << "lane " << l;
  }
}

}  // namespace
}  // namespace formation
