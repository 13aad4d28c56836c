// The barrier-certificate safety layer (docs/safety.md): the 2-D QP against
// an independent projection, the barriers' guarantees on agents driven at
// each other and at an obstacle, bit-exactness where no constraint binds,
// and the loader's checks.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "formation/onboard.hpp"
#include "formation/safety.hpp"
#include "formation/team.hpp"
#include "formation_io/scenario_file.hpp"
#include "test_support.hpp"

namespace formation {
namespace {

bool SameBits(const Vec2& a, const Vec2& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * 2) == 0;
}

TEST(SafetyQp, SatisfiedConstraintsReturnTheInputBitForBit) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-3.0, 3.0);
  for (int trial = 0; trial < 1000; ++trial) {
    const Vec2 u(U(rng), U(rng));
    std::vector<HalfPlane> cs;
    for (int k = 0; k < 5; ++k) {
      const Vec2 g(U(rng), U(rng));
      cs.push_back({g, g.dot(u) - std::abs(U(rng))});  // holds at u
    }
    const SafeInput out = MinimallyModifiedInput(u, cs, Vec2(99.0, 99.0));
    ASSERT_EQ(out.status, SafetyStatus::kUnchanged);
    ASSERT_TRUE(SameBits(out.u, u));
  }
}

TEST(SafetyQp, MatchesAnIndependentProjection) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-2.0, 2.0);
  int modified = 0;
  for (int trial = 0; trial < 300; ++trial) {
    // Constraints that share the feasible point c, so the set is not empty.
    const Vec2 c(U(rng), U(rng));
    std::vector<HalfPlane> cs;
    const int m = 1 + trial % 6;
    for (int k = 0; k < m; ++k) {
      const Vec2 g(U(rng), U(rng));
      cs.push_back({g, g.dot(c) - 0.5 * std::abs(U(rng))});
    }
    const Vec2 u(3.0 * U(rng), 3.0 * U(rng));
    const SafeInput out = MinimallyModifiedInput(u, cs, Vec2(99.0, 99.0));
    ASSERT_NE(out.status, SafetyStatus::kInfeasible);
    modified += out.status == SafetyStatus::kModified;
    for (const HalfPlane& h : cs) EXPECT_GE(h.g.dot(out.u), h.b - 1e-9);
    // The projection onto a convex set is characterised by the variational
    // inequality (u - u*) . (w - u*) <= 0 for every feasible w: checked on
    // feasible points drawn about the common point c.
    int checked = 0;
    for (int k = 0; k < 3000; ++k) {
      // c itself, and points about it at scales from 4 down to 4e-4.
      const Vec2 w = k == 0 ? c : Vec2(c + 4.0 * std::pow(10.0, -(k % 5)) * Vec2(U(rng), U(rng)));
      bool feasible = true;
      for (const HalfPlane& h : cs) feasible = feasible && h.g.dot(w) >= h.b;
      if (!feasible) continue;
      ++checked;
      ASSERT_LE((u - out.u).dot(w - out.u), 1e-9 * (1.0 + (w - out.u).norm()))
          << "trial " << trial << ": a feasible point is nearer";
    }
    EXPECT_GT(checked, 10);
  }
  EXPECT_GT(modified, 100);  // most draws violate something: the test exercises the solver
}

TEST(SafetyQp, ContradictingConstraintsFallBack) {
  // u_x >= 1 and u_x <= -1: no common point.
  const std::vector<HalfPlane> cs{{Vec2(1, 0), 1.0}, {Vec2(-1, 0), 1.0}};
  const SafeInput out = MinimallyModifiedInput(Vec2(0, 0), cs, Vec2(-4.0, 2.0));
  EXPECT_EQ(out.status, SafetyStatus::kInfeasible);
  EXPECT_TRUE(SameBits(out.u, Vec2(-4.0, 2.0)));
}

/// Two agents of StepNavigation driven at each other: no repulsion, the
/// attraction to a circle of radius 0.1 m about a fixed centre between them
/// pulls them together at the agent speed limit.
NavigationModel HeadOnModel(bool barrier) {
  NavigationModel m;
  m.formation = {.alpha_m = 0.1, .k_sk = 20.0, .k_r = 0.0};
  m.agent.max_speed_mps = 1.5;
  m.centre_law.kind = CentreLawKind::kNone;
  m.safety = {.barrier = barrier, .gamma_per_s = 2.0, .margin_m = 0.25, .radius_m = 0.5};
  return m;
}

struct TwoAgentRun {
  double min_separation_m = std::numeric_limits<double>::infinity();
  double min_psi_mps = std::numeric_limits<double>::infinity();  ///< min h' + gamma h of the pair
  long long modified = 0;
};

/// Runs the two agents for `steps` samples on the held exchange, as every
/// robot does: each steps on the states both published at the sample's start.
TwoAgentRun RunHeadOn(const NavigationModel& m, long long steps, const Vec2& p1, const Vec2& p2) {
  AgentState a = MakeAgentState(p1), b = MakeAgentState(p2);
  CentreState ca, cb;
  TwoAgentRun run;
  for (long long k = 0; k < steps; ++k) {
    const PeerState team[] = {{1, a.p_m, a.v_mps}, {2, b.p_m, b.v_mps}};
    SafetyCounts sa, sb;
    StepNavigation(m, 1, team, a, ca, sa);
    StepNavigation(m, 2, team, b, cb, sb);
    run.modified += sa.stages_modified + sb.stages_modified;
    EXPECT_EQ(sa.stages_infeasible + sb.stages_infeasible, 0);
    run.min_separation_m = std::min(run.min_separation_m, (a.p_m - b.p_m).norm());
    const BarrierValue h = PairBarrier(m.safety, a.p_m, a.v_mps, b.p_m, b.v_mps);
    run.min_psi_mps = std::min(run.min_psi_mps, h.h_dot_mps + m.safety.gamma_per_s * h.h_m);
  }
  return run;
}

TEST(SafetyBarrier, HeadOnAgentsKeepFootprintsPlusMarginApart) {
  const NavigationModel on = HeadOnModel(true);
  const double required = 2 * on.safety.radius_m + on.safety.margin_m;
  // Each agent steps on the peer's state held from the start of the sample,
  // while the peer moves at most max_speed dt during it: the discretisation
  // can cost at most that much of the separation for each of the two.
  const double tolerance = 2.0 * on.agent.max_speed_mps * on.sample_time_s;
  // Slightly off the line too, so that the tangential (curvature) terms act.
  for (const double offset : {0.0, 0.3}) {
    SCOPED_TRACE(offset);
    const TwoAgentRun off = RunHeadOn(HeadOnModel(false), 1500, Vec2(-5, offset), Vec2(5, 0));
    EXPECT_LT(off.min_separation_m, required - 0.5);  // without the layer they meet
    const TwoAgentRun safe = RunHeadOn(on, 1500, Vec2(-5, offset), Vec2(5, 0));
    EXPECT_GT(safe.modified, 0);
    EXPECT_GE(safe.min_separation_m, required - tolerance);
    // The barrier condition of the pair, h' >= -gamma h, at every sample
    // (the held exchange's error is of the order max_speed dt gamma).
    EXPECT_GE(safe.min_psi_mps, -on.safety.gamma_per_s * tolerance);
    std::printf(
        "offset %.1f m: min separation %.6f m (required %.2f m, off: %.3f m), min h' + gamma h "
        "%.2e m/s\n",
        offset, safe.min_separation_m, required, off.min_separation_m, safe.min_psi_mps);
  }
}

/// One agent attracted to a centre on the far side of a square obstacle.
NavigationModel ObstacleModel(bool barrier) {
  NavigationModel m = HeadOnModel(barrier);
  Obstacle o;
  o.id = 1;
  o.centre_m = Vec2(0, 0);
  o.half_extent_m = Vec2(1, 1);
  o.influence_m = 0.01;  // with k_OA = 0 no avoidance field: only the barrier keeps it out
  m.obstacles = {o};
  m.avoidance.k_oa = 0.0;
  return m;
}

TEST(SafetyBarrier, AgentDrivenAtAnObstacleNeverEntersIt) {
  for (const Vec2& start : {Vec2(-6, 0.0), Vec2(-6, 0.7), Vec2(-5, -4.5)}) {
    SCOPED_TRACE(start.transpose());
    for (const bool barrier : {false, true}) {
      const NavigationModel m = ObstacleModel(barrier);
      const SafetyParams& s = m.safety;
      AgentState a = MakeAgentState(start);
      CentreState c;  // at the origin: the obstacle's centre
      double min_clearance = std::numeric_limits<double>::infinity();
      double min_psi = std::numeric_limits<double>::infinity();
      for (int k = 0; k < 1500; ++k) {
        const PeerState team[] = {{1, a.p_m, a.v_mps}};
        StepNavigation(m, 1, team, a, c);
        const BarrierValue h = ObstacleBarrier(s, m.obstacles[0], a.p_m, a.v_mps);
        min_clearance = std::min(min_clearance, h.h_m + s.radius_m + s.margin_m);
        // The barrier condition of the layer: h' >= -gamma h at every sample.
        min_psi = std::min(min_psi, h.h_dot_mps + s.gamma_per_s * h.h_m);
      }
      if (!barrier) {
        EXPECT_LT(min_clearance, 0.0);  // it drives into the obstacle
        continue;
      }
      EXPECT_GT(min_clearance, 0.0);  // never inside
      // The static obstacle costs nothing to the held exchange: what is
      // left is RK4's error on a field with a kink where the constraint
      // becomes active (measured below 1e-4 m).
      EXPECT_GE(min_clearance, s.radius_m + s.margin_m - 1e-3);
      EXPECT_GE(min_psi, -1e-3);
      EXPECT_LT(min_psi, 0.05);  // the constraint was reached, not idle
      std::printf(
          "start (%.1f, %.1f): min clearance %.6f m (kept %.2f m), min h' + gamma h %.2e m/s\n",
          start.x(), start.y(), min_clearance, s.radius_m + s.margin_m, min_psi);
    }
  }
}

TEST(SafetyBarrier, FarPeersAndObstaclesLeaveTheStepBitForBit) {
  // Four agents of alpha = 3 settling from up to 5 cm off their square of
  // radius r* about (4, 5), 4.3 m apart, with an obstacle 6 m beyond the
  // square: far from every barrier, the layer on gives the bits of the
  // layer off.
  NavigationModel off;
  off.formation = {.alpha_m = 3.0, .k_sk = 100.0, .k_r = 1000.0};
  off.centre_law.kind = CentreLawKind::kNone;
  Obstacle o;
  o.centre_m = Vec2(4.0 + 3.055 + 6.0 + 1.0, 5.0);
  o.influence_m = 0.1;
  off.obstacles = {o};
  NavigationModel on = off;
  // gamma = 10 1/s, the agent's own rate (B + k_d) / M.
  on.safety = {.barrier = true, .gamma_per_s = 10.0, .margin_m = 0.25, .radius_m = 0.5};
  const double r = EquilibriumRadius(off.formation, off.agent.charge_C, 4);
  std::vector<Vec2> starts;
  for (int i = 0; i < 4; ++i) {
    const double angle = i * test::kPi / 2 + 0.1 * (i % 2);
    starts.push_back(Vec2(4, 5) + (r - 0.05 + 0.02 * i) * Vec2(std::cos(angle), std::sin(angle)));
  }
  std::vector<AgentState> a_off, a_on;
  std::vector<CentreState> c_off(4), c_on(4);
  for (const Vec2& p : starts) {
    a_off.push_back(MakeAgentState(p));
    a_on.push_back(MakeAgentState(p));
  }
  for (auto& c : c_off) c.p_m = Vec2(4, 5);
  for (auto& c : c_on) c.p_m = Vec2(4, 5);
  int modified = 0;
  double max_speed = 0.0;
  for (int k = 0; k < 300; ++k) {
    std::vector<PeerState> t_off, t_on;
    for (int i = 0; i < 4; ++i) {
      t_off.push_back({i, a_off[i].p_m, a_off[i].v_mps});
      t_on.push_back({i, a_on[i].p_m, a_on[i].v_mps});
    }
    for (int i = 0; i < 4; ++i) {
      StepNavigation(off, i, t_off, a_off[i], c_off[i]);
      SafetyCounts counts;
      StepNavigation(on, i, t_on, a_on[i], c_on[i], counts);
      modified += counts.stages_modified + counts.stages_infeasible;
      max_speed = std::max(max_speed, a_on[i].v_mps.norm());
      ASSERT_TRUE(SameBits(a_on[i].p_m, a_off[i].p_m)) << "sample " << k;
      ASSERT_TRUE(SameBits(a_on[i].v_mps, a_off[i].v_mps)) << "sample " << k;
    }
  }
  EXPECT_EQ(modified, 0);
  EXPECT_GT(max_speed, 0.5);  // they did move
}

TEST(SafetyIntegrated, LeavesTheLayerOffRunExactlyWhereItFirstActs) {
  // The 5-robot safe scenario (180 s) with the layer on and off: until the
  // first sample at which the layer changes some agent's acceleration the
  // two runs are the same bits (robots and agents); from that sample on
  // they differ. The counts are printed (docs/safety.md quotes them).
  Scenario on =
      io::LoadScenario(test::SourcePath("scenarios/integrated_alpha3_obstacle_safe.yaml"));
  ASSERT_TRUE(on.navigation.safety.barrier);
  Scenario off = on;
  off.navigation.safety.barrier = false;
  const OnboardModel model_on = on.Onboard(), model_off = off.Onboard();
  RobotTeamState a = MakeRobotTeamState(on), b = MakeRobotTeamState(off);
  std::vector<TeamEvent> events;
  std::vector<MemberSample> samples;
  long long first_acted = -1, first_different = -1;
  while (a.step < on.StepCount()) {
    const long long step = a.step;
    StepRobotTeam(on, model_on, a, events, samples);
    StepRobotTeam(off, model_off, b, events, samples);
    bool acted = false, same = true;
    for (size_t i = 0; i < a.members.size(); ++i) {
      const RobotMember& x = a.members[i];
      const RobotMember& y = b.members[i];
      acted = acted || x.onboard.safety_samples_modified + x.onboard.safety_samples_infeasible > 0;
      same = same && SameBits(x.onboard.agent.p_m, y.onboard.agent.p_m) &&
             SameBits(x.onboard.agent.v_mps, y.onboard.agent.v_mps) &&
             std::memcmp(&x.pose, &y.pose, sizeof(RobotState)) == 0;
    }
    if (acted && first_acted < 0) first_acted = step;
    if (!same && first_different < 0) first_different = step;
  }
  ASSERT_GE(first_acted, 0);  // the layer acts in this scenario
  EXPECT_EQ(first_different, first_acted);
  long long modified = 0, infeasible = 0;
  for (const RobotMember& m : a.members) {
    modified += m.onboard.safety_samples_modified;
    infeasible += m.onboard.safety_samples_infeasible;
    std::printf("robot %d: inputs changed in %lld generation samples, braked in %lld\n", m.robot_id,
                m.onboard.safety_samples_modified, m.onboard.safety_samples_infeasible);
  }
  std::printf("first acted at %.2f s; %lld / %lld robot-samples changed / braked\n",
              first_acted * on.navigation.sample_time_s, modified, infeasible);
}

std::string LoadError(const std::string& text) {
  try {
    io::ParseScenario(text, "bad.yaml");
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(SafetyScenario, KeysAreValidated) {
  const std::string base =
      test::ReadFile(test::SourcePath("scenarios/integrated_alpha3_obstacle.yaml"));
  const Scenario s = io::ParseScenario(
      base + "safety: {barrier: on, gamma_per_s: 3.0, margin_m: 0.4}\n", "ok.yaml");
  EXPECT_TRUE(s.navigation.safety.barrier);
  EXPECT_EQ(s.navigation.safety.gamma_per_s, 3.0);
  EXPECT_EQ(s.navigation.safety.margin_m, 0.4);
  EXPECT_EQ(s.navigation.safety.radius_m, s.FootprintRadius());
  EXPECT_FALSE(io::ParseScenario(base, "ok.yaml").navigation.safety.barrier);  // off by default

  const std::pair<std::string, std::string> bad[] = {
      {base + "safety: {barrier: on, gamma_per_s: 0}\n", "safety.gamma_per_s: out of range"},
      {base + "safety: {barrier: on, margin_m: -1}\n", "safety.margin_m: out of range"},
      {base + "safety: {barrier: maybe}\n", "safety.barrier: expected true or false"},
      {base + "safety: {barrier: on, gama_per_s: 2}\n", "safety.gama_per_s"},
      {test::ReadFile(test::SourcePath("scenarios/fig4_obstacle_alpha1.yaml")) +
           "safety: {barrier: on}\n",
       "safety.barrier: acts on the navigation agents of integrated runs"},
  };
  for (const auto& [text, expected] : bad) {
    const std::string message = LoadError(text);
    EXPECT_EQ(message.rfind("bad.yaml:", 0), 0u) << message;
    EXPECT_NE(message.find(expected), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace formation
