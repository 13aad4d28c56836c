// Properties of the navigation layer that follow from the math of paper
// Section III as docs/model.md reads it, not numbers copied from a run.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <string>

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

// Independent oracle of a regular polygon: the agents sorted by angle about
// c_m are the vertices of a convex polygon; a regular M-gon of circumradius
// R has every side 2 R sin(pi / M) and every interior angle pi (M - 2) / M.
// Returns the largest side error (a fraction of the ideal side) and the
// largest interior-angle error [rad]; (inf, inf) for fewer than 3 agents.
struct PolygonDefects {
  double side_fraction = std::numeric_limits<double>::infinity();
  double interior_angle_rad = std::numeric_limits<double>::infinity();
};
PolygonDefects RegularPolygonDefects(std::vector<Vec2> p, const Vec2& c_m, double radius_m) {
  PolygonDefects d;
  const int m = static_cast<int>(p.size());
  if (m < 3) return d;
  std::sort(p.begin(), p.end(), [&](const Vec2& a, const Vec2& b) {
    return std::atan2(a.y() - c_m.y(), a.x() - c_m.x()) <
           std::atan2(b.y() - c_m.y(), b.x() - c_m.x());
  });
  const double side = 2.0 * radius_m * std::sin(std::numbers::pi / m);
  const double interior = std::numbers::pi * (m - 2) / m;
  d.side_fraction = d.interior_angle_rad = 0.0;
  for (int k = 0; k < m; ++k) {
    const Vec2& prev = p[(k + m - 1) % m];
    const Vec2& next = p[(k + 1) % m];
    d.side_fraction = std::max(d.side_fraction, std::abs((next - p[k]).norm() - side) / side);
    const Vec2 a = prev - p[k], b = next - p[k];
    const double angle = std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
    d.interior_angle_rad = std::max(d.interior_angle_rad, std::abs(std::abs(angle) - interior));
  }
  return d;
}

std::vector<Vec2> Positions(std::span<const PeerState> team) {
  std::vector<Vec2> p;
  for (const PeerState& a : team) p.push_back(a.p_m);
  return p;
}

// A regular N-gon about the centre, of the radius r* that solves the force
// balance k_sk r (r^2 - alpha^2) = k_r q^2 / (4 r^2) sum csc(pi j / N)
// (EquilibriumRadius, checked against that balance below): side lengths and
// interior angles (the oracle above), and MeasureShape agrees.
void ExpectRegularPolygon(const Scenario& s, const TeamState& state, double radius_tol_fraction,
                          double gap_tol_rad) {
  const Vec2 c = state.members.front().centre.p_m;
  const int n = static_cast<int>(state.exchange.size());
  const double r_star = EquilibriumRadius(s.navigation.formation, s.navigation.agent.charge_C, n);
  const PolygonDefects d = RegularPolygonDefects(Positions(state.exchange), c, r_star);
  EXPECT_LE(d.side_fraction, radius_tol_fraction) << "N=" << n << " r*=" << r_star;
  EXPECT_LE(d.interior_angle_rad, gap_tol_rad) << "N=" << n;
  std::vector<double> scratch;
  const FormationShape shape =
      MeasureShape(s.navigation.formation, s.navigation.agent.charge_C, state.exchange, c, scratch);
  EXPECT_LE(shape.max_radius_error_m, radius_tol_fraction * shape.predicted_radius_m)
      << "N=" << n << " r*=" << shape.predicted_radius_m;
  EXPECT_LE(shape.max_gap_error_rad, gap_tol_rad) << "N=" << n;
}

std::vector<PeerState> RegularRing(int n, double r, const Vec2& c, double phase) {
  std::vector<PeerState> team;
  for (int k = 0; k < n; ++k) {
    const double a = phase + 2.0 * std::numbers::pi * k / n;
    team.push_back({k, c + r * Vec2(std::cos(a), std::sin(a)), Vec2::Zero()});
  }
  return team;
}

TEST(PolygonOracle, AcceptsRegularPolygonsAndRejectsDistortedOnes) {
  const FormationParams f{1.0, 33.3, 111.1};
  const Vec2 c(2.0, -1.0);
  for (int n = 3; n <= 12; ++n) {
    const double r = EquilibriumRadius(f, 1.0, n);
    std::vector<double> scratch;
    const auto regular = RegularRing(n, r, c, 0.3);
    const PolygonDefects ok = RegularPolygonDefects(Positions(regular), c, r);
    EXPECT_LT(ok.side_fraction, 1e-12);
    EXPECT_LT(ok.interior_angle_rad, 1e-12);
    // One vertex 2 % further out: both the oracle and MeasureShape see it.
    auto out = regular;
    out[1].p_m = c + 1.02 * (out[1].p_m - c);
    const PolygonDefects d_out = RegularPolygonDefects(Positions(out), c, r);
    EXPECT_GT(std::max(d_out.side_fraction, d_out.interior_angle_rad), 1e-2) << "N=" << n;
    EXPECT_GT(MeasureShape(f, 1.0, out, c, scratch).max_radius_error_m, 1e-2 * r);
    // One vertex 3 degrees along the circle.
    auto along = regular;
    along[2].p_m = c + Eigen::Rotation2Dd(3.0 * std::numbers::pi / 180.0) * (along[2].p_m - c);
    const PolygonDefects d_along = RegularPolygonDefects(Positions(along), c, r);
    EXPECT_GT(d_along.interior_angle_rad, 1e-2) << "N=" << n;
    EXPECT_GT(MeasureShape(f, 1.0, along, c, scratch).max_gap_error_rad, 1e-2);
    // The regular polygon of another radius.
    const PolygonDefects d_r =
        RegularPolygonDefects(Positions(RegularRing(n, 1.05 * r, c, 0.3)), c, r);
    EXPECT_GT(d_r.side_fraction, 1e-2);
  }
}

// A diverged team (one agent's position NaN or infinite) is never measured
// as a formation: std::max drops NaN operands, which once made such a team a
// perfect polygon and its run "converged".
TEST(PolygonOracle, NonFiniteTeamIsNotAFormation) {
  const FormationParams f{1.0, 33.3, 111.1};
  const Vec2 c(0.0, 0.0);
  std::vector<double> scratch;
  for (const double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    auto team = RegularRing(4, EquilibriumRadius(f, 1.0, 4), c, 0.0);
    team[0].p_m.x() = bad;
    const FormationShape shape = MeasureShape(f, 1.0, team, c, scratch);
    EXPECT_FALSE(shape.max_radius_error_m <= 0.05 * shape.predicted_radius_m) << bad;
    EXPECT_FALSE(shape.max_gap_error_rad <= 0.1) << bad;
  }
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

// Largest formation force (Eqs. 2-3) on any agent of `team` about c_m.
double MaxFormationForce(const Scenario& s, std::span<const PeerState> team, const Vec2& c_m) {
  double max_force = 0.0;
  for (const PeerState& p : team) {
    max_force =
        std::max(max_force, FormationForce(s.navigation.formation, s.navigation.agent.charge_C,
                                           p.robot_id, p.p_m, c_m, team)
                                .norm());
  }
  return max_force;
}

TEST(Formation, RandomTeamsEndInANamedEquilibrium) {
  // Random starts of N = 3..12 agents, alpha = 0.3..3, from several seeds.
  // Eqs. 2-3 have more than one stable equilibrium, so a team may end as
  // the regular N-gon of radius r* or centre-trapped (one agent at the
  // centre, a regular (N-1)-ring around it); ClassifyEndState must name the
  // one it reached, and each kind is confirmed independently: no formation
  // force left on any agent, and the polygon oracle (sides and interior
  // angles) on the ring. "Not converged" after the run is a failure.
  std::map<std::string, int> count;
  for (unsigned seed : {2024u, 7u, 4242u}) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> n_dist(3, 12);
    std::uniform_real_distribution<double> alpha_dist(0.3, 3.0);
    for (int trial = 0; trial < 12; ++trial) {
      const int n = n_dist(rng);
      const double alpha = alpha_dist(rng);
      Scenario s = FixedCentreScenario(n, alpha, rng);
      // 40 s, then up to 300 s in steps of 10 s until the team is in the
      // polygon or the trap, or has come to rest elsewhere: equilibria away
      // from those two can take minutes to settle.
      s.duration_s = 300.0;
      TeamState end = MakeTeamState(s);
      std::vector<TeamEvent> events;
      const FormationParams& f = s.navigation.formation;
      EndState e;
      for (long long until = 4000; until <= s.StepCount(); until += 1000) {
        while (end.step < until) StepTeam(s, end, events);
        e = ClassifyEndState(f, 1.0, end.exchange, end.members.front().centre.p_m, Vec2::Zero());
        if (e.kind == EndStateKind::kPolygon || e.kind == EndStateKind::kCentreTrapped ||
            e.max_relative_speed_mps < 1e-9 * alpha) {
          break;
        }
      }
      SCOPED_TRACE("seed " + std::to_string(seed) + " trial " + std::to_string(trial) +
                   ": N=" + std::to_string(n) + " alpha=" + std::to_string(alpha) + " after " +
                   std::to_string(end.step / 100) + " s");
      const Vec2 c = end.members.front().centre.p_m;
      // The centre has no force on it: it stays where it started.
      EXPECT_LT((c - s.centre_initial.p_m).norm(), 1e-12);
      ++count[EndStateName(e.kind)];
      // Scale of the force terms at the formation radius.
      const double force_scale = f.k_sk * alpha * alpha * alpha;
      double max_speed = 0.0;
      for (const PeerState& p : end.exchange) max_speed = std::max(max_speed, p.v_mps.norm());
      if (e.kind != EndStateKind::kPolygon) {
        // What a team that did not end in the polygon looks like: its
        // distances from the centre, in units of alpha.
        std::vector<double> radii;
        for (const PeerState& p : end.exchange) radii.push_back((p.p_m - c).norm() / alpha);
        std::sort(radii.begin(), radii.end());
        std::string text;
        for (double r : radii) text += " " + std::to_string(r).substr(0, 5);
        std::printf(
            "[ end state  ] seed %u trial %d: N=%d alpha=%.3f after %lld s: %s, |p - c| / "
            "alpha:%s\n",
            seed, trial, n, alpha, end.step / 100, EndStateName(e.kind), text.c_str());
      }
      switch (e.kind) {
        case EndStateKind::kPolygon:
          ExpectRegularPolygon(s, end, 1e-3, 1e-2);
          EXPECT_LT(MaxFormationForce(s, end.exchange, c), 1e-3 * force_scale);
          break;
        case EndStateKind::kCentreTrapped: {
          ASSERT_EQ(e.trapped_robots.size(), 1u);
          std::vector<PeerState> ring;
          for (const PeerState& p : end.exchange) {
            if (p.robot_id == e.trapped_robots[0]) {
              EXPECT_LT((p.p_m - c).norm(), 1e-2 * alpha);
            } else {
              ring.push_back(p);
            }
          }
          ASSERT_EQ(ring.size(), static_cast<size_t>(n - 1));
          const PolygonDefects d =
              RegularPolygonDefects(Positions(ring), c, e.predicted_ring_radius_m);
          EXPECT_LE(d.side_fraction, 1e-3);
          EXPECT_LE(d.interior_angle_rad, 1e-2);
          EXPECT_LT(MaxFormationForce(s, end.exchange, c), 1e-3 * force_scale);
          break;
        }
        case EndStateKind::kOtherEquilibrium:
          // At rest, not a polygon: then it must be a true equilibrium.
          EXPECT_LT(MaxFormationForce(s, end.exchange, c), 1e-3 * force_scale);
          EXPECT_GT(RegularPolygonDefects(Positions(end.exchange), c, EquilibriumRadius(f, 1.0, n))
                        .side_fraction,
                    1e-3);
          break;
        case EndStateKind::kStraggler:
          // A straggler lies at an obstacle's influence zone: these teams have no obstacle.
          ADD_FAILURE() << "a straggler in a team without obstacles";
          break;
        case EndStateKind::kNotConverged:
          ADD_FAILURE() << "still moving after " << s.duration_s << " s: max speed " << max_speed
                        << " m/s";
          break;
      }
      EXPECT_LT(max_speed, 1e-2 * alpha);
    }
  }
  int total = 0;
  for (const auto& [kind, k] : count) total += k;
  EXPECT_EQ(total, 36);
  std::printf("[ end states ] %d random teams:", total);
  for (const char* kind : {"polygon", "centre_trapped", "other_equilibrium", "not_converged"}) {
    std::printf(" %s %d", kind, count[kind]);
  }
  std::printf("\n");
}

TEST(CentreEscape, RandomTeamsEndAsPolygonsOfRadiusRStar) {
  // The remedy (docs/model.md#remedy-centre-escape) vanishes beyond
  // radius_fraction r* < r*, so the regular N-gon of radius r* is still an
  // equilibrium; it must also be where random teams end. N = 3..9 (beyond,
  // at small alpha, the polygon itself is unstable: docs/model.md#remedy-centre-escape),
  // alpha log-uniform in 0.3..3, the remedy's default radius and gain 1.
  // Each start is also run without the remedy, to see that the set holds
  // teams that end centre-trapped there.
  int trapped_without = 0, polygons_with = 0;
  for (unsigned seed : {2024u, 7u, 4242u}) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> n_dist(3, 9);
    std::uniform_real_distribution<double> log_alpha(std::log(0.3), std::log(3.0));
    for (int trial = 0; trial < 10; ++trial) {
      const int n = n_dist(rng);
      const double alpha = std::exp(log_alpha(rng));
      Scenario s = FixedCentreScenario(n, alpha, rng);
      s.duration_s = 120.0;
      SCOPED_TRACE("seed " + std::to_string(seed) + " trial " + std::to_string(trial) +
                   ": N=" + std::to_string(n) + " alpha=" + std::to_string(alpha));
      const FormationParams& f = s.navigation.formation;
      for (bool remedy : {false, true}) {
        s.navigation.centre_escape.gain = remedy ? 1.0 : 0.0;
        TeamState end = MakeTeamState(s);
        std::vector<TeamEvent> events;
        EndState e;
        for (long long until = 4000; until <= s.StepCount(); until += 1000) {
          while (end.step < until) StepTeam(s, end, events);
          e = ClassifyEndState(f, 1.0, end.exchange, end.members.front().centre.p_m, Vec2::Zero());
          if (e.kind == EndStateKind::kPolygon) break;
        }
        if (!remedy) {
          if (e.kind == EndStateKind::kCentreTrapped) ++trapped_without;
          continue;
        }
        EXPECT_EQ(e.kind, EndStateKind::kPolygon) << EndStateName(e.kind);
        if (e.kind != EndStateKind::kPolygon) continue;
        ++polygons_with;
        // Radius r* and regular gaps, by the independent oracle and the
        // metrics, and no force left (the remedy is zero at r*).
        ExpectRegularPolygon(s, end, 1e-3, 1e-2);
        const Vec2 c = end.members.front().centre.p_m;
        EXPECT_LT(MaxFormationForce(s, end.exchange, c), 1e-3 * f.k_sk * alpha * alpha * alpha);
      }
    }
  }
  std::printf(
      "[ centre escape ] 30 random teams: %d centre-trapped without the remedy, %d "
      "polygons with it\n",
      trapped_without, polygons_with);
  EXPECT_GT(trapped_without, 0) << "no start of the set is trapped without the remedy";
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
