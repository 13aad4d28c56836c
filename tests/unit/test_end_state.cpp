// End states of a navigation team (docs/model.md#end-states): the
// regular N-gon of radius r*, the centre-trapped equilibrium (one agent at
// the centre, N-1 on a regular ring) and the classifier that names them.
// The expected radii follow from the force balance of Eqs. 2-3, evaluated
// here with the force law itself (FormationForce), not with the classifier.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>

#include "formation/metrics.hpp"
#include "formation/navigation.hpp"
#include "test_support.hpp"

namespace formation {
namespace {

FormationParams Scaled(double alpha) {
  return {alpha, ScaledAttractionGain(alpha), ScaledRepulsionGain(alpha)};
}

// `m` agents on a regular ring of radius r about c (ids 1..m, first at angle
// phase), plus an agent at c (id 0) if `with_centre`; all moving at v.
std::vector<PeerState> Ring(int m, double r, const Vec2& c, double phase, bool with_centre,
                            const Vec2& v = Vec2::Zero()) {
  std::vector<PeerState> team;
  if (with_centre) team.push_back({0, c, v});
  for (int k = 0; k < m; ++k) {
    const double a = phase + 2.0 * std::numbers::pi * k / m;
    team.push_back({k + 1, c + r * Vec2(std::cos(a), std::sin(a)), v});
  }
  return team;
}

double MaxForce(const FormationParams& f, std::span<const PeerState> team, const Vec2& c) {
  double max_force = 0.0;
  for (const PeerState& p : team) {
    max_force = std::max(max_force, FormationForce(f, 1.0, p.robot_id, p.p_m, c, team).norm());
  }
  return max_force;
}

TEST(RingEquilibriumRadius, WithoutACentreAgentIsThePolygonRadius) {
  for (double alpha : {0.3, 1.0, 3.0}) {
    for (int n = 2; n <= 12; ++n) {
      EXPECT_NEAR(RingEquilibriumRadius(Scaled(alpha), 1.0, n, 0),
                  EquilibriumRadius(Scaled(alpha), 1.0, n), 1e-12 * alpha);
    }
  }
}

TEST(RingEquilibriumRadius, NoNetForceOnTheCentreTrappedConfiguration) {
  // Every agent of the ring and the one at the centre feel no force: the
  // configuration is an equilibrium of Eqs. 2-3. The same ring at the
  // polygon radius r*(N-1) is not (the centre agent pushes it outwards).
  for (double alpha : {0.3, 1.0, 3.0}) {
    const FormationParams f = Scaled(alpha);
    for (int m = 2; m <= 11; ++m) {
      const Vec2 c(0.7, -1.3);
      const double r = RingEquilibriumRadius(f, 1.0, m, 1);
      EXPECT_GT(r, EquilibriumRadius(f, 1.0, m));
      const double scale = f.k_sk * r * (r * r - alpha * alpha);  // size of each force term
      EXPECT_LT(MaxForce(f, Ring(m, r, c, 0.4, true), c), 1e-9 * scale) << "M=" << m;
      EXPECT_GT(MaxForce(f, Ring(m, EquilibriumRadius(f, 1.0, m), c, 0.4, true), c), 1e-3 * scale);
    }
  }
}

TEST(ClassifyEndState, ARegularPolygonIsAPolygonWhereverItIsAndHoweverItMoves) {
  for (double alpha : {0.3, 1.0, 3.0}) {
    const FormationParams f = Scaled(alpha);
    for (int n = 2; n <= 12; ++n) {
      for (const Vec2& v : {Vec2(0, 0), Vec2(0.8, -0.3)}) {
        const Vec2 c(-4.0, 2.5);
        const auto team = Ring(n, EquilibriumRadius(f, 1.0, n), c, 0.1 * n, false, v);
        const EndState e = ClassifyEndState(f, 1.0, team, c, v);
        EXPECT_EQ(e.kind, EndStateKind::kPolygon) << "N=" << n << " alpha=" << alpha;
        EXPECT_TRUE(e.trapped_robots.empty());
        EXPECT_EQ(e.ring_size, n);
        EXPECT_LT(e.max_ring_radius_error_m, 1e-9 * alpha);
      }
    }
  }
}

TEST(ClassifyEndState, ADistortedPolygonIsNotAPolygon) {
  const FormationParams f = Scaled(1.0);
  const Vec2 c(0, 0);
  for (int n = 3; n <= 12; ++n) {
    const double r = EquilibriumRadius(f, 1.0, n);
    // One agent 10 % further out.
    auto team = Ring(n, r, c, 0.2, false);
    team[1].p_m = c + 1.1 * (team[1].p_m - c);
    EXPECT_EQ(ClassifyEndState(f, 1.0, team, c, Vec2::Zero()).kind, EndStateKind::kOtherEquilibrium)
        << "N=" << n;
    // One agent moved 15 degrees along the circle.
    team = Ring(n, r, c, 0.2, false);
    team[2].p_m = Eigen::Rotation2Dd(15.0 * std::numbers::pi / 180.0) * team[2].p_m;
    EXPECT_EQ(ClassifyEndState(f, 1.0, team, c, Vec2::Zero()).kind, EndStateKind::kOtherEquilibrium)
        << "N=" << n;
    // The right shape at the wrong radius (the (N+1)-gon's).
    team = Ring(n, EquilibriumRadius(f, 1.0, n + 3), c, 0.2, false);
    EXPECT_NE(ClassifyEndState(f, 1.0, team, c, Vec2::Zero()).kind, EndStateKind::kPolygon);
    // The right shape, still moving relative to the centre.
    team = Ring(n, r, c, 0.2, false);
    team[0].v_mps = Vec2(0.05, 0.0);
    EXPECT_EQ(ClassifyEndState(f, 1.0, team, c, Vec2::Zero()).kind, EndStateKind::kNotConverged);
  }
}

TEST(ClassifyEndState, NamesTheTrappedRobot) {
  for (double alpha : {0.3, 1.0, 3.0}) {
    const FormationParams f = Scaled(alpha);
    for (int m = 2; m <= 11; ++m) {
      const Vec2 c(1.0, 1.0);
      auto team = Ring(m, RingEquilibriumRadius(f, 1.0, m, 1), c, 0.0, true);
      team[0].robot_id = 42;
      const EndState e = ClassifyEndState(f, 1.0, team, c, Vec2::Zero());
      EXPECT_EQ(e.kind, EndStateKind::kCentreTrapped) << "M=" << m;
      EXPECT_EQ(e.trapped_robots, std::vector<int>{42});
      EXPECT_EQ(e.ring_size, m);
      // The same ring 10 % off the trapped radius is not that equilibrium,
      // nor is it with its first agent moved 15 degrees along it.
      for (double factor : {0.9, 1.1}) {
        team = Ring(m, factor * RingEquilibriumRadius(f, 1.0, m, 1), c, 0.0, true);
        EXPECT_NE(ClassifyEndState(f, 1.0, team, c, Vec2::Zero()).kind,
                  EndStateKind::kCentreTrapped);
      }
      team = Ring(m, RingEquilibriumRadius(f, 1.0, m, 1), c, 0.0, true);
      team[1].p_m = c + Eigen::Rotation2Dd(15.0 * std::numbers::pi / 180.0) * (team[1].p_m - c);
      EXPECT_NE(ClassifyEndState(f, 1.0, team, c, Vec2::Zero()).kind, EndStateKind::kCentreTrapped);
    }
  }
}

// A fixed-centre team started in the trapped configuration (robot 5 at the
// centre, N-1 on the ring of the trapped radius), every agent moved by 1 %
// of alpha in a different direction, run for duration_s.
TeamState RunPerturbedTrappedStart(int n, double alpha, double duration_s) {
  Scenario s;
  s.name = "trapped";
  s.navigation.formation = Scaled(alpha);
  s.centre_initial.p_m = Vec2(1.0, -2.0);
  s.duration_s = duration_s;
  const double r = RingEquilibriumRadius(s.navigation.formation, 1.0, n - 1, 1);
  for (const PeerState& p : Ring(n - 1, r, s.centre_initial.p_m, 0.3, true)) {
    RobotSpec spec;
    spec.id = p.robot_id + 5;
    spec.position_m =
        p.p_m + 0.01 * alpha * Vec2(std::cos(3.0 * p.robot_id), std::sin(5.0 * p.robot_id));
    s.robots.push_back(spec);
  }
  return test::RunTeam(s);
}

// Eigenvalues (ascending) of the Jacobian d f_k / d p_j of the formation
// forces of `team` about a fixed centre, by central differences. The forces
// are the gradient of a potential (Eqs. 2-3: a quartic well and 1/r
// repulsion), so the Jacobian is symmetric, and with the damping of Eq. 1 an
// equilibrium is stable exactly when no eigenvalue is positive; the
// rotation about the centre is a zero eigenvalue.
Eigen::VectorXd JacobianEigenvalues(const FormationParams& f, std::vector<PeerState> team,
                                    const Vec2& c) {
  const int n = static_cast<int>(team.size());
  const double h = 1e-5 * f.alpha_m;
  Eigen::MatrixXd J(2 * n, 2 * n);
  for (int j = 0; j < 2 * n; ++j) {
    const double original = team[j / 2].p_m[j % 2];
    Eigen::VectorXd plus(2 * n), minus(2 * n);
    for (double sign : {1.0, -1.0}) {
      team[j / 2].p_m[j % 2] = original + sign * h;
      Eigen::VectorXd& out = sign > 0 ? plus : minus;
      for (int k = 0; k < n; ++k) {
        out.segment<2>(2 * k) = FormationForce(f, 1.0, team[k].robot_id, team[k].p_m, c, team);
      }
    }
    team[j / 2].p_m[j % 2] = original;
    J.col(j) = (plus - minus) / (2.0 * h);
  }
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(0.5 * (J + J.transpose())).eigenvalues();
}

TEST(ClassifyEndState, ATrappedStartStaysTrappedExactlyWhereTheTrapIsStable) {
  // The trap is an equilibrium for every N and alpha (above); whether it is
  // stable follows from the linearisation. Where it is, a perturbed start
  // returns to it under the real dynamics and the classifier names the
  // trapped robot; where it is not, the team leaves it (and is not called
  // centre-trapped).
  int stable = 0, unstable = 0;
  for (double alpha : {0.3, 0.5, 1.0, 3.0}) {
    const FormationParams f = Scaled(alpha);
    for (int n : {3, 4, 6, 9, 12}) {
      const Vec2 c(1.0, -2.0);
      const Eigen::VectorXd ev = JacobianEigenvalues(
          f, Ring(n - 1, RingEquilibriumRadius(f, 1.0, n - 1, 1), c, 0.3, true), c);
      const double tol = 1e-6 * f.k_sk * alpha * alpha;  // stiffnesses are ~ k_sk alpha^2
      const bool is_unstable = ev[2 * n - 1] > tol;
      const bool is_stable = ev[2 * n - 1] <= tol && ev[2 * n - 2] < -tol;  // one zero: rotation
      if (!is_stable && !is_unstable) continue;  // marginal: the linearisation cannot tell
      (is_stable ? stable : unstable)++;
      const TeamState end = RunPerturbedTrappedStart(n, alpha, 40.0);
      const Vec2 c_end = end.members.front().centre.p_m;
      const EndState e = ClassifyEndState(f, 1.0, end.exchange, c_end, Vec2::Zero());
      SCOPED_TRACE("N=" + std::to_string(n) + " alpha=" + std::to_string(alpha) +
                   " largest eigenvalues " + std::to_string(ev[2 * n - 1]) + ", " +
                   std::to_string(ev[2 * n - 2]) + " -> " + EndStateName(e.kind));
      if (is_stable) {
        EXPECT_EQ(e.kind, EndStateKind::kCentreTrapped);
        EXPECT_EQ(e.trapped_robots, std::vector<int>{5});
        EXPECT_LT((end.exchange.front().p_m - c_end).norm(), 1e-3 * alpha);
        EXPECT_LT(e.max_ring_radius_error_m, 1e-3 * e.predicted_ring_radius_m);
      } else {
        EXPECT_NE(e.kind, EndStateKind::kCentreTrapped);
        EXPECT_GT((end.exchange.front().p_m - c_end).norm(), 0.1 * alpha);
      }
    }
  }
  std::printf("[ trap       ] stable for %d, unstable for %d of the (N, alpha) tried\n", stable,
              unstable);
  EXPECT_GE(stable, 3);
  EXPECT_GE(unstable, 3);
}

TEST(ClassifyEndState, AnEmptyOrMovingTeamHasNotConverged) {
  const FormationParams f = Scaled(1.0);
  EXPECT_EQ(ClassifyEndState(f, 1.0, {}, Vec2::Zero(), Vec2::Zero()).kind,
            EndStateKind::kNotConverged);
  const auto team = Ring(5, EquilibriumRadius(f, 1.0, 5), Vec2::Zero(), 0.0, false, Vec2(1, 0));
  // At rest in the frame of a centre moving with it, moving in a fixed one.
  EXPECT_EQ(ClassifyEndState(f, 1.0, team, Vec2::Zero(), Vec2(1, 0)).kind, EndStateKind::kPolygon);
  EXPECT_EQ(ClassifyEndState(f, 1.0, team, Vec2::Zero(), Vec2::Zero()).kind,
            EndStateKind::kNotConverged);
}

// A diverged run (inf or NaN in a state) is never an equilibrium. std::max
// drops a NaN operand, so without an explicit rule an all-NaN team measures
// zero errors and zero speed: a perfect polygon at rest.
TEST(ClassifyEndState, ANonFiniteTeamHasNotConverged) {
  const FormationParams f = Scaled(1.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const int n = 5;
  const auto polygon = Ring(n, EquilibriumRadius(f, 1.0, n), Vec2::Zero(), 0.0, false);
  ASSERT_EQ(ClassifyEndState(f, 1.0, polygon, Vec2::Zero(), Vec2::Zero()).kind,
            EndStateKind::kPolygon);
  auto expect_diverged = [&](std::vector<PeerState> team, Vec2 c, Vec2 v_c, const char* what) {
    const EndState e = ClassifyEndState(f, 1.0, team, c, v_c);
    EXPECT_EQ(e.kind, EndStateKind::kNotConverged) << what;
    EXPECT_EQ(e.max_ring_radius_error_m, inf) << what;
    EXPECT_EQ(e.max_ring_gap_error_rad, inf) << what;
    EXPECT_EQ(e.max_relative_speed_mps, inf) << what;
    EXPECT_TRUE(e.trapped_robots.empty()) << what;
  };
  for (double bad : {nan, inf, -inf}) {
    std::vector<PeerState> all = polygon;
    for (PeerState& p : all) p.p_m = p.v_mps = Vec2(bad, bad);
    expect_diverged(all, Vec2::Zero(), Vec2::Zero(), "whole team");
    expect_diverged(all, Vec2(bad, bad), Vec2(bad, bad), "whole team and centre");
    for (int k = 0; k < n; ++k) {
      std::vector<PeerState> one = polygon;
      one[k].p_m.y() = bad;
      expect_diverged(one, Vec2::Zero(), Vec2::Zero(), "one position");
      one = polygon;
      one[k].v_mps.x() = bad;
      expect_diverged(one, Vec2::Zero(), Vec2::Zero(), "one velocity");
    }
    expect_diverged(polygon, Vec2(bad, 0.0), Vec2::Zero(), "centre");
    expect_diverged(polygon, Vec2::Zero(), Vec2(0.0, bad), "centre velocity");
  }
  // A centre-trapped team made non-finite is not centre_trapped either.
  std::vector<PeerState> trapped =
      Ring(n - 1, RingEquilibriumRadius(f, 1.0, n - 1, 1), Vec2::Zero(), 0.0, true);
  ASSERT_EQ(ClassifyEndState(f, 1.0, trapped, Vec2::Zero(), Vec2::Zero()).kind,
            EndStateKind::kCentreTrapped);
  trapped[2].v_mps = Vec2(nan, nan);
  expect_diverged(trapped, Vec2::Zero(), Vec2::Zero(), "trapped");
}

TEST(MeasureShape, ANonFiniteTeamIsOutOfEveryTolerance) {
  const FormationParams f = Scaled(1.0);
  std::vector<double> scratch;
  for (double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    auto team = Ring(4, EquilibriumRadius(f, 1.0, 4), Vec2::Zero(), 0.0, false);
    team[1].p_m.x() = bad;
    const FormationShape s = MeasureShape(f, 1.0, team, Vec2::Zero(), scratch);
    EXPECT_EQ(s.max_radius_error_m, std::numeric_limits<double>::infinity());
    EXPECT_EQ(s.max_gap_error_rad, std::numeric_limits<double>::infinity());
    RunMetrics metrics;
    NavigationModel model;
    model.formation = f;
    model.agent.charge_C = 1.0;
    metrics.Add(model, 0.0, team, Vec2::Zero());
    EXPECT_LT(metrics.converged_since_s(), 0.0);
  }
}

TEST(WorstOf, ANanIsTheWorstValueAndFiniteValuesAreStdMax) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(WorstOf(1.0, nan), inf);
  EXPECT_EQ(WorstOf(nan, 1.0), inf);
  EXPECT_EQ(WorstOf(nan, nan), inf);
  EXPECT_EQ(WorstOf(0.0, inf), inf);
  EXPECT_EQ(WorstOf(-inf, -1.0), -1.0);
  for (double a : {-2.5, 0.0, 1e-300, 3.0}) {
    for (double b : {-2.5, 0.0, 1e-300, 3.0}) EXPECT_EQ(WorstOf(a, b), std::max(a, b));
  }
}

TEST(TrackingMetrics, ANonFiniteSampleMakesEveryMaximumInfinite) {
  TrackingMetrics metrics({7});
  RobotParams limits;
  TrackingOutput out;
  out.torques.left_Nm = 0.1;
  out.torques.right_Nm = -0.2;
  RobotState pose;
  Reference ref;
  metrics.Add(7, pose, ref, out, limits, 0.01, true);
  EXPECT_EQ(metrics.robots()[0].peak_torque_Nm, 0.2);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out.torques.left_Nm = nan;
  out.rho_e_m = nan;
  pose.v_mps = nan;
  pose.omega_radps = nan;
  pose.x_m = nan;
  metrics.Add(7, pose, ref, out, limits, 0.01, true);
  const RobotTrackingStats& r = metrics.robots()[0];
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(r.peak_torque_Nm, inf);
  EXPECT_EQ(r.max_speed_mps, inf);
  EXPECT_EQ(r.max_turn_rate_radps, inf);
  EXPECT_EQ(r.max_batch_end_error_m, inf);
  EXPECT_EQ(r.by_mode[static_cast<size_t>(out.mode)].max_abs[0], inf);
}

// ClassifyTeamEndState: the straggler at an influence zone's edge. A circular
// obstacle of radius 1 and r_a = 2 placed so that the detached agent's
// boundary distance is exactly `d` (DistanceToBoundary of a circle is
// |p - centre| - radius, so the obstacle centre lies d + 1 beyond it).
Obstacle CircleAt(const Vec2& p, const Vec2& away, double d) {
  Obstacle o;
  o.id = 9;
  o.shape = ObstacleShape::kCircle;
  o.radius_m = 1.0;
  o.influence_m = 2.0;
  o.centre_m = p + (d + o.radius_m) * away.normalized();
  return o;
}

TEST(ClassifyTeamEndState, APolygonIsAPolygonWhateverTheObstacles) {
  for (double alpha : {1.0, 3.0}) {
    const FormationParams f = Scaled(alpha);
    for (int n = 3; n <= 6; ++n) {
      const Vec2 c(2.0, -1.0);
      const double r = EquilibriumRadius(f, 1.0, n);
      const auto team = Ring(n, r, c, 0.3, false);
      // The zone's outer edge passes through an agent of the ring.
      const Obstacle o = CircleAt(team[0].p_m, team[0].p_m - c, 2.0);
      const std::vector<Obstacle> obstacles{o};
      const EndState e = ClassifyTeamEndState(f, 1.0, obstacles, team, c, Vec2::Zero());
      EXPECT_EQ(e.kind, EndStateKind::kPolygon) << "N=" << n;
      EXPECT_TRUE(e.straggler_robots.empty());
    }
  }
}

TEST(ClassifyTeamEndState, OneAgentDetachedAtAZoneEdgeIsAStragglerMovingOrNot) {
  const EndStateTolerance tol;
  for (double alpha : {1.0, 3.0}) {
    const FormationParams f = Scaled(alpha);
    for (int n = 3; n <= 6; ++n) {
      const Vec2 c(0.0, 0.0);
      const double r = EquilibriumRadius(f, 1.0, n);
      auto team = Ring(n, r, c, 0.0, false);
      team[1].robot_id = 7;
      const Vec2 out = (team[1].p_m - c).normalized();
      team[1].p_m = c + 4.0 * r * out;  // nearest mate > 3 r* away
      for (double d_over_ra :
           {1.0, 1.0 - 0.9 * tol.zone_edge_fraction, 1.0 + 0.9 * tol.zone_edge_fraction}) {
        const std::vector<Obstacle> obstacles{CircleAt(team[1].p_m, out, 2.0 * d_over_ra)};
        for (const Vec2& v : {Vec2(0, 0), Vec2(0.02, -0.01)}) {
          team[1].v_mps = v;
          const EndState e = ClassifyTeamEndState(f, 1.0, obstacles, team, c, Vec2::Zero());
          EXPECT_EQ(e.kind, EndStateKind::kStraggler) << "N=" << n << " d/r_a=" << d_over_ra;
          EXPECT_EQ(e.straggler_robots, std::vector<int>{7});
        }
      }
    }
  }
}

TEST(ClassifyTeamEndState, NotAStragglerAwayFromTheEdgeOrWithTwoDetachedOrOnTheRing) {
  const EndStateTolerance tol;
  const FormationParams f = Scaled(3.0);
  const Vec2 c(0.0, 0.0);
  for (int n = 3; n <= 6; ++n) {
    const double r = EquilibriumRadius(f, 1.0, n);
    auto team = Ring(n, r, c, 0.0, false);
    const Vec2 out = (team[1].p_m - c).normalized();
    team[1].p_m = c + 4.0 * r * out;
    // Inside the zone, beyond the edge band, outside it, no obstacle at all:
    // the detached agent at rest leaves another equilibrium.
    for (double d_over_ra :
         {0.5, 1.0 - 1.1 * tol.zone_edge_fraction, 1.0 + 1.1 * tol.zone_edge_fraction, 3.0}) {
      const std::vector<Obstacle> obstacles{CircleAt(team[1].p_m, out, 2.0 * d_over_ra)};
      EXPECT_EQ(ClassifyTeamEndState(f, 1.0, obstacles, team, c, Vec2::Zero()).kind,
                EndStateKind::kOtherEquilibrium)
          << "N=" << n << " d/r_a=" << d_over_ra;
    }
    EXPECT_EQ(ClassifyTeamEndState(f, 1.0, {}, team, c, Vec2::Zero()).kind,
              EndStateKind::kOtherEquilibrium);
    // A second agent detached the other way: two stragglers are not one.
    auto two = team;
    two[0].p_m = c + Vec2(0.0, -4.0 * r);
    const std::vector<Obstacle> edge{CircleAt(team[1].p_m, out, 2.0)};
    EXPECT_NE(ClassifyTeamEndState(f, 1.0, edge, two, c, Vec2::Zero()).kind,
              EndStateKind::kStraggler)
        << "N=" << n;
    // Off the ring but not detached (its nearest mate within 2 r*): the
    // agent 20 % further out at the zone edge is a distorted polygon.
    auto near = Ring(n, r, c, 0.0, false);
    near[1].p_m = c + 1.2 * r * (near[1].p_m - c).normalized();
    const std::vector<Obstacle> near_edge{CircleAt(near[1].p_m, near[1].p_m - c, 2.0)};
    EXPECT_EQ(ClassifyTeamEndState(f, 1.0, near_edge, near, c, Vec2::Zero()).kind,
              EndStateKind::kOtherEquilibrium);
  }
}

TEST(ClassifyTeamEndState, DetachedMeansTheNearestMateBeyondDetachFactorRStar) {
  // Three agents: two a distance r* apart, the third on their perpendicular
  // bisector, its nearest mate just inside / outside detach_factor r*.
  const EndStateTolerance tol;
  const FormationParams f = Scaled(1.0);
  const double r = EquilibriumRadius(f, 1.0, 3);
  for (double factor : {0.98, 1.02}) {
    const double h = std::sqrt(std::pow(factor * tol.detach_factor * r, 2) - 0.25 * r * r);
    std::vector<PeerState> team{{1, Vec2(-0.5 * r, 0.0), Vec2::Zero()},
                                {2, Vec2(0.5 * r, 0.0), Vec2::Zero()},
                                {3, Vec2(0.0, h), Vec2::Zero()}};
    const std::vector<Obstacle> obstacles{CircleAt(team[2].p_m, Vec2(0, 1), 2.0)};
    const EndState e = ClassifyTeamEndState(f, 1.0, obstacles, team, Vec2::Zero(), Vec2::Zero());
    EXPECT_EQ(e.kind == EndStateKind::kStraggler, factor > 1.0) << factor;
  }
}

TEST(ClassifyTeamEndState, TrappedAndNonFiniteTeamsKeepTheirClass) {
  const FormationParams f = Scaled(3.0);
  const Vec2 c(1.0, 1.0);
  auto team = Ring(4, RingEquilibriumRadius(f, 1.0, 4, 1), c, 0.0, true);
  const std::vector<Obstacle> obstacles{CircleAt(team[1].p_m, team[1].p_m - c, 2.0)};
  EXPECT_EQ(ClassifyTeamEndState(f, 1.0, obstacles, team, c, Vec2::Zero()).kind,
            EndStateKind::kCentreTrapped);
  team[2].p_m.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ClassifyTeamEndState(f, 1.0, obstacles, team, c, Vec2::Zero()).kind,
            EndStateKind::kNotConverged);
  EXPECT_STREQ(EndStateName(EndStateKind::kStraggler), "straggler");
}

}  // namespace
}  // namespace formation
