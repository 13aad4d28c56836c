// The plain scalar StepNavigation (one agent, what a robot_node runs) and the
// fast team stepper StepNavigationTeam (SIMD lanes, what formation_sim runs)
// give every agent the same state, bit for bit: every field of AgentState
// and CentreState, on random teams and on the navigation layer of every
// shipped scenario, on every instruction set this CPU runs, with the exact
// sums and with the far-field option, with and without the centre-escape
// remedy.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "formation/navigation.hpp"
#include "formation/team.hpp"
#include "formation_io/scenario_file.hpp"
#include "test_support.hpp"

namespace formation {
namespace {

std::vector<InstructionSet> AvailableSets() {
  std::vector<InstructionSet> sets;
  for (InstructionSet isa : {InstructionSet::kScalar, InstructionSet::kSse2, InstructionSet::kAvx2,
                             InstructionSet::kAvx512}) {
    if (IsAvailable(isa)) sets.push_back(isa);
  }
  return sets;
}

std::uint64_t Bits(double x) {
  return std::bit_cast<std::uint64_t>(x);
}

/// Empty if a and b hold the same bits in every field, else what differs.
std::string Difference(const AgentState& a, const CentreState& ca, const AgentState& b,
                       const CentreState& cb) {
  std::ostringstream d;
  auto vec = [&](const char* name, const Vec2& u, const Vec2& v) {
    if (Bits(u.x()) != Bits(v.x()) || Bits(u.y()) != Bits(v.y())) {
      d.precision(17);
      d << name << " (" << u.transpose() << ") vs (" << v.transpose() << ") ";
    }
  };
  vec("p", a.p_m, b.p_m);
  vec("v", a.v_mps, b.v_mps);
  for (int j = 0; j < kMaxObstacles; ++j) {
    const ObstacleContact &x = a.contacts[j], &y = b.contacts[j];
    if (x.phase != y.phase) d << "phase[" << j << "] ";
    vec("entry_force", x.entry_force_N, y.entry_force_N);
    if (Bits(x.sigma) != Bits(y.sigma)) d << "sigma[" << j << "] ";
  }
  vec("centre p", ca.p_m, cb.p_m);
  vec("centre v", ca.v_mps, cb.v_mps);
  if (ca.waypoint_index != cb.waypoint_index) d << "waypoint_index ";
  return d.str();
}

/// One agent and its centre copy.
struct Member {
  int robot_id = 0;
  AgentState agent;
  CentreState centre;
};

/// Steps `members` on `exchange` for `samples` samples, plainly (one
/// StepNavigation per agent) and with StepNavigationTeam on every available
/// instruction set, comparing every state bit after every sample. Only the
/// members listed in `stepped` are advanced (the others stay as published,
/// like peers whose own process is elsewhere).
struct Comparison {
  long long compared = 0;  ///< agent-samples compared, over all instruction sets
  long long moved = 0;     ///< agent-samples in which the agent moved
  long long in_zone = 0;   ///< agent-samples spent inside an obstacle's zone
  long long escaping = 0;  ///< agent-samples started inside the centre-escape radius (option on)
};
Comparison CompareSteppers(NavigationModel model, std::vector<Member> members,
                           const std::vector<size_t>& stepped, int samples) {
  auto publish = [](const std::vector<Member>& ms) {
    std::vector<PeerState> exchange;
    for (const Member& m : ms) exchange.push_back({m.robot_id, m.agent.p_m, m.agent.v_mps});
    return exchange;
  };
  const std::vector<InstructionSet> sets = AvailableSets();
  std::vector<std::vector<Member>> fast(sets.size(), members);
  std::vector<NavigationScratch> scratch(sets.size());
  Comparison c;
  for (int k = 0; k < samples; ++k) {
    const std::vector<PeerState> exchange = publish(members);
    for (size_t i : stepped) {
      const Vec2 before = members[i].agent.p_m;
      if (model.centre_escape.gain > 0.0) {
        const double r_star = EquilibriumRadius(model.formation, model.agent.charge_C,
                                                static_cast<int>(exchange.size()));
        if ((before - members[i].centre.p_m).norm() <
            model.centre_escape.radius_fraction * r_star) {
          ++c.escaping;
        }
      }
      StepNavigation(model, members[i].robot_id, exchange, members[i].agent, members[i].centre);
      // A diverging run would compare NaNs, whose sign bits the instruction
      // sets need not agree on: the cases must stay finite.
      if (!members[i].agent.p_m.allFinite() || !members[i].agent.v_mps.allFinite()) {
        ADD_FAILURE() << "robot " << members[i].robot_id << " diverged at sample " << k << " alpha "
                      << model.formation.alpha_m << " k_sk " << model.formation.k_sk << " k_r "
                      << model.formation.k_r << " substeps " << model.substeps << " law "
                      << int(model.centre_law.kind) << " p0 " << exchange[i].p_m.transpose()
                      << " n " << members.size();
        return c;
      }
      if (members[i].agent.p_m != before) ++c.moved;
      for (const ObstacleContact& contact : members[i].agent.contacts) {
        if (contact.phase == ZonePhase::kInside) ++c.in_zone;
      }
    }
    for (size_t s = 0; s < sets.size(); ++s) {
      model.repulsion.instruction_set = sets[s];
      const std::vector<PeerState> fast_exchange = publish(fast[s]);
      std::vector<AgentSlot> slots;
      for (size_t i : stepped) {
        slots.push_back({fast[s][i].robot_id, &fast[s][i].agent, &fast[s][i].centre});
      }
      StepNavigationTeam(model, fast_exchange, slots, scratch[s]);
      for (size_t i : stepped) {
        const std::string diff =
            Difference(members[i].agent, members[i].centre, fast[s][i].agent, fast[s][i].centre);
        if (!diff.empty()) {
          ADD_FAILURE() << InstructionSetName(sets[s]) << ": robot " << members[i].robot_id
                        << " differs after sample " << k << ": " << diff;
          return c;
        }
        ++c.compared;
      }
    }
  }
  return c;
}

/// A random navigation model for n agents: gains, substeps, obstacles of
/// both shapes just outside the formation, either entry force, a speed limit
/// or none, every centre law. The gains follow the stable family of
/// bench/sim_bench.cpp (neighbours about 1 m apart or more, radial stiffness
/// a few times the neighbours' transverse one), so no case diverges.
NavigationModel RandomModel(std::mt19937_64& rng, int n, double far_field_m) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  NavigationModel m;
  m.formation.alpha_m = std::max(0.5 + 2.5 * u(rng), n / (2.0 * std::numbers::pi));
  m.formation.k_r = 111.1 * (0.5 + u(rng));
  const double d = 2.0 * std::numbers::pi * m.formation.alpha_m / std::max(n, 2);
  m.formation.k_sk = (2.0 + 2.0 * u(rng)) * 2.08 * m.formation.k_r / (d * d * d) /
                     (2.0 * m.formation.alpha_m * m.formation.alpha_m);
  m.substeps = 3 + static_cast<int>(rng() % 4);  // the field near a boundary is stiff
  m.avoidance.k_oa = 0.2 + 2.0 * u(rng);
  m.avoidance.entry_force = rng() % 2 ? EntryForce::kDamping : EntryForce::kFormation;
  m.agent.max_speed_mps = rng() % 2 ? 0.5 + 2.0 * u(rng) : 0.0;
  m.repulsion.far_field_m = far_field_m;
  switch (rng() % 4) {
    case 0:
      m.centre_law.kind = CentreLawKind::kNone;
      break;
    case 1:
      m.centre_law.kind = CentreLawKind::kConstant;
      m.centre_law.force_N = Vec2(8.0 * u(rng) - 4.0, 8.0 * u(rng) - 4.0);
      break;
    case 2:
      m.centre_law.kind = CentreLawKind::kSinusoidal;
      m.centre_law.force_N = Vec2(2.0 + 4.0 * u(rng), 0.0);
      m.centre_law.amplitude_N = 6.0 * u(rng);
      m.centre_law.length_m = 0.5 + 3.0 * u(rng);
      break;
    default:
      m.centre_law.kind = CentreLawKind::kWaypoints;
      m.centre_law.waypoints_m = {Vec2(0.1, 0.1), Vec2(3.0, 0.0), Vec2(3.0, -3.0)};
      m.centre_law.waypoint_tolerance_m = 0.5;
      break;
  }
  const double outer = 1.15 * m.formation.alpha_m + 0.3;  // agents start inside this radius
  Obstacle rect;
  rect.id = 4;
  rect.shape = ObstacleShape::kRectangle;
  rect.half_extent_m = Vec2(0.2 + 0.6 * u(rng), 0.2 + 0.6 * u(rng));
  rect.centre_m = Vec2(outer + rect.half_extent_m.x() + 0.5 * u(rng), u(rng) - 0.5);
  rect.influence_m = 0.5 + 1.5 * u(rng);
  Obstacle circle;
  circle.id = 9;
  circle.shape = ObstacleShape::kCircle;
  circle.radius_m = 0.2 + 0.6 * u(rng);
  circle.centre_m = Vec2(u(rng) - 0.5, -(outer + circle.radius_m + 0.5 * u(rng)));
  circle.influence_m = 0.5 + 1.5 * u(rng);
  m.obstacles = {rect, circle};
  return m;
}

/// n agents with ascending, non-contiguous ids, near the formation circle
/// about the origin (angles and radii jittered) with random velocities; some
/// start as having been inside an obstacle's zone, with a frozen entry
/// force (phase "inside", left at the first substep, or "left"). (Peers at
/// an agent's own position, which the sums skip, are covered lane by lane in
/// bench/core_equivalence_test.cpp: in a moving team they blow up at once.)
std::vector<Member> RandomTeam(std::mt19937_64& rng, int n, const NavigationModel& model) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double alpha = model.formation.alpha_m;
  std::vector<Member> team;
  int id = static_cast<int>(rng() % 3);
  for (int i = 0; i < n; ++i) {
    Member m;
    m.robot_id = id;
    id += 1 + static_cast<int>(rng() % 4);
    const double angle = 2.0 * std::numbers::pi * (i + 0.2 * u(rng)) / n;
    const double radius = alpha * (1.0 + 0.15 * u(rng));
    m.agent = MakeAgentState(radius * Vec2(std::cos(angle), std::sin(angle)),
                             Vec2(1.5 * u(rng), 1.5 * u(rng)));
    for (size_t j = 0; j < model.obstacles.size(); ++j) {
      // A frozen entry force only outside the zone (a random one inside it
      // could point into the obstacle, which the law does not survive).
      const Obstacle& o = model.obstacles[j];
      if (rng() % 3 != 0 || DistanceToBoundary(o, m.agent.p_m).distance_m <= o.influence_m)
        continue;
      ObstacleContact& c = m.agent.contacts[j];
      c.phase = rng() % 2 ? ZonePhase::kInside : ZonePhase::kLeft;
      c.entry_force_N = Vec2(2.0 * u(rng), 2.0 * u(rng));
      c.sigma = rng() % 2 ? 1.0 : -1.0;
    }
    m.centre.p_m = Vec2(0.1 * u(rng), 0.1 * u(rng));
    team.push_back(m);
  }
  return team;
}

/// far_field_m, centre-escape gain (0 = off).
using Variant = std::pair<double, double>;
class RandomTeams : public ::testing::TestWithParam<Variant> {};

TEST_P(RandomTeams, TeamStepperGivesThePlainStepsBits) {
  const auto [far_field_m, escape_gain] = GetParam();
  std::mt19937_64 rng(20261216u + static_cast<unsigned>(far_field_m * 10) +
                      static_cast<unsigned>(escape_gain * 100));
  Comparison total;
  for (int trial = 0; trial < 24; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 40);  // one lane group or several, partial ones
    NavigationModel model = RandomModel(rng, n, far_field_m);
    std::vector<Member> team = RandomTeam(rng, n, model);
    if (escape_gain > 0.0) {
      // The remedy on: the team starts near alpha, inside radius_fraction
      // r*; sometimes one agent exactly at its centre copy (the push's fixed
      // direction).
      model.centre_escape.gain = escape_gain * (0.5 + (rng() % 100) / 100.0);
      model.centre_escape.radius_fraction = 0.5 + 0.5 * (rng() % 100) / 100.0;
      if (trial % 2 == 0) team.back().agent.p_m = team.back().centre.p_m;
    }
    std::vector<size_t> stepped;
    for (size_t i = 0; i < team.size(); ++i) {
      // Mostly every agent; sometimes a subset (peers stepped elsewhere).
      if (trial % 3 != 2 || rng() % 2 == 0) stepped.push_back(i);
    }
    const Comparison c = CompareSteppers(model, team, stepped, 40);
    if (HasFailure()) return;
    total.compared += c.compared;
    total.moved += c.moved;
    total.in_zone += c.in_zone;
    total.escaping += c.escaping;
  }
  // The comparisons were of moving agents, some inside an obstacle's zone
  // and, with the remedy on, at least one in twenty of them pushed by it.
  EXPECT_GT(total.compared, 0);
  const long long per_set = total.compared / static_cast<long long>(AvailableSets().size());
  EXPECT_GT(total.moved, per_set / 2);
  EXPECT_GT(total.in_zone, 0);
  if (escape_gain > 0.0) {
    EXPECT_GT(total.escaping, per_set / 20);  // not a vacuous pass
  }
}

INSTANTIATE_TEST_SUITE_P(ExactFarFieldAndCentreEscape, RandomTeams,
                         ::testing::Values(Variant{0.0, 0.0}, Variant{1.5, 0.0}, Variant{0.0, 1.0},
                                           Variant{1.5, 1.0}),
                         [](const auto& info) {
                           return std::string(info.param.first > 0 ? "FarField" : "Exact") +
                                  (info.param.second > 0 ? "CentreEscape" : "");
                         });

TEST(ShippedScenarios, TeamStepperGivesThePlainStepsBits) {
  // The navigation layer of every shipped scenario (navigation, tracking and
  // integrated alike), all robots stepped from their initial positions for
  // the scenario's duration (at most 40 s).
  int scenarios = 0;
  long long in_zone = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::SourcePath("scenarios"))) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().filename().string());
    const Scenario s = io::LoadScenario(entry.path().string());
    std::vector<Member> team;
    std::vector<size_t> stepped;
    for (const RobotSpec& r : s.robots) {
      team.push_back({r.id, MakeAgentState(r.position_m), s.centre_initial});
      stepped.push_back(team.size() - 1);
    }
    const int samples = static_cast<int>(std::min<long long>(s.StepCount(), 4000));
    const Comparison c = CompareSteppers(s.navigation, team, stepped, samples);
    if (HasFailure()) return;
    EXPECT_GT(c.moved, 0);
    in_zone += c.in_zone;
    ++scenarios;
  }
  EXPECT_GE(scenarios, 10);
  EXPECT_GT(in_zone, 0) << "no shipped scenario reached an obstacle's zone";
}

TEST(InstructionSets, NamesParseAndTheBestIsAvailable) {
  EXPECT_TRUE(IsAvailable(InstructionSet::kScalar));
  EXPECT_TRUE(IsAvailable(BestInstructionSet()));
  for (InstructionSet isa : AvailableSets()) {
    const std::optional<InstructionSet> parsed = ParseInstructionSet(InstructionSetName(isa));
    ASSERT_TRUE(parsed.has_value()) << InstructionSetName(isa);
    EXPECT_EQ(*parsed, isa);
  }
  EXPECT_EQ(ParseInstructionSet("best"), BestInstructionSet());
  EXPECT_FALSE(ParseInstructionSet("avx9000").has_value());
  EXPECT_FALSE(ParseInstructionSet("").has_value());
}

TEST(EquilibriumRadius, SameAnswerEveryCallWithNothingKept) {
  // The radius is a pure function: interleaved calls with other arguments do
  // not change what a call returns.
  FormationParams a, b;
  b.alpha_m = 3.0;
  b.k_sk = ScaledAttractionGain(3.0);
  b.k_r = ScaledRepulsionGain(3.0);
  const double ra = EquilibriumRadius(a, 1.0, 4), rb = EquilibriumRadius(b, 1.0, 4);
  EXPECT_EQ(Bits(EquilibriumRadius(a, 1.0, 4)), Bits(ra));
  EXPECT_EQ(Bits(EquilibriumRadius(b, 1.0, 4)), Bits(rb));
  EXPECT_NE(ra, rb);
}

}  // namespace
}  // namespace formation
