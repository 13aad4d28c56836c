// Properties of the navigation layer that follow from the math of paper
// Section III as docs/model.md reads it, not numbers copied from a run.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>

#include "formation/metrics.hpp"
#include "formation/navigation.hpp"
#include "test_support.hpp"

namespace formation {
namespace {

using test::RunTeam;

Scenario FixedCentreScenario(int n, double alpha, std::mt19937& rng) {
  Scenario s;
  s.name = "random";
  s.navigation.formation = {alpha, ScaledAttractionGain(alpha), ScaledRepulsionGain(alpha)};
  s.navigation.sample_time_s = 0.01;
  s.navigation.substeps = 5;
  s.centre_initial.p_m = Vec2(1.0, -2.0);
  std::uniform_real_distribution<double> offset(-2.0 * alpha, 2.0 * alpha);
  for (int i = 0; i < n; ++i) {
    RobotSpec r;
    r.id = 10 + 3 * i;  // ids need not be contiguous
    // Keep agents apart so that the start is not an extreme impulse.
    for (bool ok = false; !ok;) {
      r.position_m = s.centre_initial.p_m + Vec2(offset(rng), offset(rng));
      ok = true;
      for (const RobotSpec& other : s.robots) {
        ok = ok && (other.position_m - r.position_m).norm() > 0.2 * alpha;
      }
    }
    s.robots.push_back(r);
  }
  return s;
}

// A regular N-gon about the centre, of the radius r* that solves the force
// balance k_sk r (r^2 - alpha^2) = k_r q^2 / (4 r^2) sum csc(pi j / N).
void ExpectRegularPolygon(const Scenario& s, const TeamState& state, double radius_tol_fraction,
                          double gap_tol_rad) {
  std::vector<double> scratch;
  const Vec2 c = state.members.front().centre.p_m;
  const FormationShape shape =
      MeasureShape(s.navigation.formation, s.navigation.agent.charge_C, state.exchange, c, scratch);
  EXPECT_LE(shape.max_radius_error_m, radius_tol_fraction * shape.predicted_radius_m)
      << "N=" << state.exchange.size() << " r*=" << shape.predicted_radius_m;
  EXPECT_LE(shape.max_gap_error_rad, gap_tol_rad) << "N=" << state.exchange.size();
}

TEST(EquilibriumRadius, SolvesTheForceBalance) {
  for (double alpha : {0.5, 1.0, 3.0}) {
    const FormationParams f{alpha, ScaledAttractionGain(alpha), ScaledRepulsionGain(alpha)};
    for (int n = 2; n <= 12; ++n) {
      const double r = EquilibriumRadius(f, 1.0, n);
      double csc = 0.0;
      for (int j = 1; j < n; ++j) csc += 1.0 / std::sin(std::numbers::pi * j / n);
      EXPECT_NEAR(f.k_sk * r * (r * r - alpha * alpha), f.k_r * csc / (4.0 * r * r), 1e-9);
      EXPECT_GT(r, alpha);  // repulsion always pushes the polygon outwards
    }
  }
}

TEST(EquilibriumRadius, ZeroNetForceOnTheRegularPolygon) {
  // On the predicted polygon every agent feels no force (Eqs. 2-3).
  const FormationParams f{1.0, 33.3, 111.1};
  for (int n = 3; n <= 8; ++n) {
    const double r = EquilibriumRadius(f, 1.0, n);
    std::vector<PeerState> team;
    for (int k = 0; k < n; ++k) {
      const double a = 2.0 * std::numbers::pi * k / n + 0.3;
      team.push_back({k, Vec2(r * std::cos(a), r * std::sin(a)), Vec2::Zero()});
    }
    for (const PeerState& p : team) {
      EXPECT_LT(FormationForce(f, 1.0, p.robot_id, p.p_m, Vec2::Zero(), team).norm(), 1e-9);
    }
  }
}

TEST(Repulsion, IsAntisymmetricAndSumsToZero) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  const FormationParams f{1.0, 33.3, 111.1};
  std::vector<PeerState> team;
  for (int k = 0; k < 6; ++k) team.push_back({k, Vec2(u(rng), u(rng)), Vec2::Zero()});
  Vec2 total = Vec2::Zero();
  for (const PeerState& p : team) total += RepulsionForce(f, 1.0, p.robot_id, p.p_m, team);
  EXPECT_LT(total.norm(), 1e-9);
  // Pairwise: the force of j on i is minus the force of i on j.
  const std::vector<PeerState> pair{team[0], team[1]};
  EXPECT_LT(
      (RepulsionForce(f, 1.0, 0, team[0].p_m, pair) + RepulsionForce(f, 1.0, 1, team[1].p_m, pair))
          .norm(),
      1e-12);
  // Inverse-square law: doubling the distance quarters the force.
  const std::vector<PeerState> near{{0, Vec2(0, 0), Vec2::Zero()}, {1, Vec2(1, 0), Vec2::Zero()}};
  const std::vector<PeerState> far{{0, Vec2(0, 0), Vec2::Zero()}, {1, Vec2(2, 0), Vec2::Zero()}};
  EXPECT_NEAR(RepulsionForce(f, 1.0, 0, Vec2(0, 0), near).norm(),
              4.0 * RepulsionForce(f, 1.0, 0, Vec2(0, 0), far).norm(), 1e-12);
}

TEST(FormationForce, InvariantUnderRotationAndTranslation) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  const FormationParams f{2.0, 66.6, 444.4};
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Rotation2Dd rot(u(rng));
    const Vec2 shift(u(rng), u(rng)), c(u(rng), u(rng));
    std::vector<PeerState> team, moved;
    for (int k = 0; k < 5; ++k) {
      const Vec2 p(u(rng), u(rng));
      team.push_back({k, p, Vec2::Zero()});
      moved.push_back({k, rot * p + shift, Vec2::Zero()});
    }
    for (int k = 0; k < 5; ++k) {
      const Vec2 f0 = FormationForce(f, 1.0, k, team[k].p_m, c, team);
      const Vec2 f1 = FormationForce(f, 1.0, k, moved[k].p_m, rot * c + shift, moved);
      EXPECT_LT((rot * f0 - f1).norm(), 1e-9 * (1.0 + f0.norm()));
    }
  }
}

TEST(Formation, RandomTeamsConvergeToTheRegularPolygonOfThePredictedRadius) {
  std::mt19937 rng(2024);
  std::uniform_int_distribution<int> n_dist(3, 8);
  std::uniform_real_distribution<double> alpha_dist(0.5, 3.0);
  for (int trial = 0; trial < 12; ++trial) {
    const int n = n_dist(rng);
    const double alpha = alpha_dist(rng);
    Scenario s = FixedCentreScenario(n, alpha, rng);
    s.duration_s = 30.0;
    const TeamState end = RunTeam(s);
    SCOPED_TRACE("trial " + std::to_string(trial) + ": N=" + std::to_string(n) +
                 " alpha=" + std::to_string(alpha));
    ExpectRegularPolygon(s, end, 1e-3, 1e-2);
    // The centre has no force on it: it stays where it started.
    EXPECT_LT((end.members.front().centre.p_m - s.centre_initial.p_m).norm(), 1e-12);
  }
}

TEST(Formation, CentreCopiesAreBitIdenticalAcrossRobots) {
  // Decentralised: every robot integrates its own copy of the centre from
  // the shared exchange only, so all copies agree to the last bit.
  const Scenario s = io::LoadScenario(test::SourcePath("scenarios/fig4_obstacle_alpha1.yaml"));
  const TeamState end = RunTeam(s, 2000);
  for (const TeamMember& m : end.members) {
    EXPECT_EQ(m.centre.p_m.x(), end.members.front().centre.p_m.x());
    EXPECT_EQ(m.centre.p_m.y(), end.members.front().centre.p_m.y());
  }
}

TEST(Malfunction, RemainingAgentsReformAnNMinusOneGon) {
  std::mt19937 rng(99);
  for (int n : {4, 5, 7}) {
    Scenario s = FixedCentreScenario(n, 1.5, rng);
    s.duration_s = 40.0;
    const int leaving = s.robots[1].id;
    s.faults.push_back({leaving, 10.0, FaultKind::kLeave});
    const TeamState end = RunTeam(s);
    ASSERT_EQ(end.exchange.size(), static_cast<size_t>(n - 1));
    for (const PeerState& p : end.exchange) EXPECT_NE(p.robot_id, leaving);
    SCOPED_TRACE("N=" + std::to_string(n) + " -> " + std::to_string(n - 1));
    ExpectRegularPolygon(s, end, 1e-3, 1e-2);
  }
}

TEST(Swarming, CentreReachesTheTerminalSpeedOfItsForce) {
  // Eq. 4 under a constant force: c' -> f / (B + k_d).
  Scenario s = io::LoadScenario(test::SourcePath("scenarios/swarm_alpha3.yaml"));
  s.navigation.centre_law.kind = CentreLawKind::kConstant;
  s.navigation.centre_law.force_N = Vec2(8.0, -3.0);
  s.faults.clear();
  const TeamState end = RunTeam(s, 1000);
  const double damping = s.navigation.agent.damping_Nspm + s.navigation.agent.extra_damping_Nspm;
  EXPECT_LT((end.members.front().centre.v_mps - Vec2(8.0, -3.0) / damping).norm(), 1e-6);
}

TEST(Swarming, SinusoidalLawKeepsTheRadiiNearTheEquilibrium) {
  // Paper alpha = 3 swarming: the centre's mean x-speed tends to
  // f_x / (B + k_d) = 0.8 m/s and the agents stay near r*
  // (docs/model.md#properties-the-tests-check).
  Scenario s = io::LoadScenario(test::SourcePath("scenarios/swarm_alpha3.yaml"));
  s.faults.clear();
  TeamState state = MakeTeamState(s);
  std::vector<TeamEvent> events;
  const double r_star = EquilibriumRadius(s.navigation.formation, 1.0, 4);
  while (state.step < s.StepCount()) {
    StepTeam(s, state, events);
    if (state.step * s.navigation.sample_time_s < 2.0) continue;  // initial transient
    for (const PeerState& p : state.exchange) {
      const double r = (p.p_m - state.members.front().centre.p_m).norm();
      EXPECT_NEAR(r, r_star, 0.02 * r_star);
    }
  }
  const double damping = s.navigation.agent.damping_Nspm + s.navigation.agent.extra_damping_Nspm;
  EXPECT_NEAR(state.members.front().centre.v_mps.x(), 8.0 / damping, 1e-3);
}

TEST(Waypoints, CentreVisitsEveryWaypointAndStopsAtTheLast) {
  Scenario s = io::LoadScenario(test::SourcePath("scenarios/fig2_n4_alpha1.yaml"));
  CentreLaw& law = s.navigation.centre_law;
  law.kind = CentreLawKind::kWaypoints;
  law.waypoints_m = {Vec2(3, 0), Vec2(3, 3), Vec2(-1, 2)};
  law.max_force_N = 5.0;
  s.duration_s = 40.0;
  TeamState state = MakeTeamState(s);
  std::vector<TeamEvent> events;
  std::vector<double> closest(law.waypoints_m.size(), 1e9);
  double max_speed = 0.0;
  while (state.step < s.StepCount()) {
    StepTeam(s, state, events);
    const CentreState& c = state.members.front().centre;
    for (size_t i = 0; i < closest.size(); ++i)
      closest[i] = std::min(closest[i], (c.p_m - law.waypoints_m[i]).norm());
    max_speed = std::max(max_speed, c.v_mps.norm());
  }
  for (double d : closest) EXPECT_LE(d, law.waypoint_tolerance_m + 1e-9);
  const double damping = s.navigation.agent.damping_Nspm + s.navigation.agent.extra_damping_Nspm;
  EXPECT_LE(max_speed, law.max_force_N / damping + 1e-9);  // bounded force => bounded speed
  EXPECT_LT((state.members.front().centre.p_m - law.waypoints_m.back()).norm(), 0.01);
}

TEST(ObstacleGeometry, DistanceToBoundaryOfRectangleAndCircle) {
  Obstacle rect;
  rect.centre_m = Vec2(5, 5.8);
  rect.half_extent_m = Vec2(1, 1);
  EXPECT_NEAR(DistanceToBoundary(rect, Vec2(7.5, 5.8)).distance_m, 1.5, 1e-12);           // face
  EXPECT_NEAR(DistanceToBoundary(rect, Vec2(7, 7.8)).distance_m, std::sqrt(2.0), 1e-12);  // corner
  EXPECT_NEAR(DistanceToBoundary(rect, Vec2(5.2, 5.8)).distance_m, -0.8, 1e-12);          // inside
  EXPECT_TRUE(DistanceToBoundary(rect, Vec2(7, 7.8)).normal.isApprox(Vec2(1, 1).normalized()));
  Obstacle circle;
  circle.shape = ObstacleShape::kCircle;
  circle.radius_m = 2.0;
  EXPECT_NEAR(DistanceToBoundary(circle, Vec2(0, 3)).distance_m, 1.0, 1e-12);
  EXPECT_TRUE(DistanceToBoundary(circle, Vec2(0, 3)).normal.isApprox(Vec2(0, 1)));
}

TEST(ObstacleAvoidance, RotatingFieldIsTangentAndDoesNotOpposeTheEntryForce) {
  AvoidanceParams a;
  Obstacle o;
  ObstacleContact contact;
  contact.phase = ZonePhase::kInside;
  contact.entry_force_N = Vec2(2, 0.5);
  contact.sigma = 1.0;
  const Vec2 n(0, -1);  // agent below the obstacle
  const Vec2 f = AvoidanceForce(a, o, contact, 0.3, n, Vec2(100, 100));
  const Vec2 field = f - contact.entry_force_N;
  EXPECT_NEAR(field.dot(n), 0.0, 1e-12);  // purely tangential
  // Magnitude k_OA |f_entry| (1/r - 1/r_a) / r^2.
  EXPECT_NEAR(field.norm(), a.k_oa * contact.entry_force_N.norm() * (1 / 0.3 - 1.0) / 0.09, 1e-9);
  // At the edge of the zone the field vanishes: continuity with f_entry.
  EXPECT_LT((AvoidanceForce(a, o, contact, o.influence_m, n, Vec2::Zero()) - contact.entry_force_N)
                .norm(),
            1e-12);
}

TEST(ObstacleAvoidance, Fig4NoAgentEntersTheObstacleAndTheFormationReforms) {
  const Scenario s = io::LoadScenario(test::SourcePath("scenarios/fig4_obstacle_alpha1.yaml"));
  ASSERT_EQ(s.navigation.obstacles.size(), 1u);
  TeamState state = MakeTeamState(s);
  std::vector<TeamEvent> events;
  RunMetrics metrics;
  bool any_entered = false;
  while (state.step < s.StepCount()) {
    StepTeam(s, state, events);
    for (const TeamEvent& e : events) any_entered |= e.kind == TeamEvent::Kind::kZoneEntered;
    metrics.Add(s.navigation, state.step * s.navigation.sample_time_s, state.exchange,
                state.members.front().centre.p_m);
  }
  EXPECT_TRUE(any_entered) << "the scenario must actually exercise the avoidance law";
  EXPECT_GT(metrics.min_obstacle_clearance_m(), 0.0);  // never inside the rectangle
  // The team went past the obstacle and re-formed (within 5 % of r*, 10 degrees:
  // docs/model.md#properties-the-tests-check).
  EXPECT_GT(state.members.front().centre.p_m.y(), s.navigation.obstacles[0].centre_m.y() + 2.0);
  ExpectRegularPolygon(s, state, 0.05, 10.0 * std::numbers::pi / 180.0);
}

TEST(Integrator, StableForAlpha3WhereExplicitEulerIsNot) {
  // The radial mode at alpha = 3 has eigenvalues near -5 +- 42i: explicit
  // Euler at 0.01 s amplifies it; RK4 with substeps damps it.
  const Scenario s = io::LoadScenario(test::SourcePath("scenarios/fixed_centre_alpha3.yaml"));
  for (int substeps : {1, 5}) {
    Scenario t = s;
    t.navigation.substeps = substeps;
    const TeamState end = RunTeam(t);
    SCOPED_TRACE("substeps " + std::to_string(substeps));
    ExpectRegularPolygon(t, end, 1e-3, 1e-2);
  }
  // The same forces integrated by explicit Euler at 0.01 s blow up.
  std::vector<PeerState> team;
  for (const RobotSpec& r : s.robots) team.push_back({r.id, r.position_m, Vec2::Zero()});
  const Vec2 c = s.centre_initial.p_m;
  double max_radius = 0.0;
  for (int k = 0; k < 400 && max_radius < 1e3; ++k) {
    std::vector<PeerState> next = team;
    for (size_t i = 0; i < team.size(); ++i) {
      const Vec2 f =
          FormationForce(s.navigation.formation, 1.0, team[i].robot_id, team[i].p_m, c, team);
      next[i].p_m += 0.01 * team[i].v_mps;
      next[i].v_mps += 0.01 * PointMassAcceleration(s.navigation.agent, f, team[i].v_mps);
      max_radius = std::max(max_radius, (next[i].p_m - c).norm());
    }
    team = next;
  }
  EXPECT_GT(max_radius, 1e3) << "explicit Euler was expected to diverge at alpha = 3";
}

}  // namespace
}  // namespace formation
