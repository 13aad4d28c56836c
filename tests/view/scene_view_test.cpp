// The derived state of formation_spy serve (scene_view.hpp): left / lost
// from the sequence of ticks and outputs, r* against the force balance it
// solves, the influence-zone outline at its distance from the obstacle.
#include "scene_view.hpp"

#include <gtest/gtest.h>

#include "run_history.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace formation::spy::scene {
namespace {

struct Tick {
  formation_msgs_WorldTick msg{};
  std::vector<formation_msgs_RobotPose> poses;
};

// A tick of `n` robots (ids 1..n) at step k; `inactive` lists robots the
// world has made inactive.
Tick MakeTick(long long k, int n, std::vector<int> inactive = {}) {
  Tick t;
  for (int id = 1; id <= n; ++id) {
    formation_msgs_RobotPose p{};
    p.robot_id = id;
    p.active = true;
    for (int i : inactive) p.active = p.active && i != id;
    p.x_m = id;
    t.poses.push_back(p);
  }
  t.msg.step = k;
  t.msg.time_s = 0.01 * static_cast<double>(k);
  t.msg.robots._length = static_cast<uint32_t>(t.poses.size());
  t.msg.robots._maximum = t.msg.robots._length;
  t.msg.robots._buffer = t.poses.data();
  return t;
}

formation_msgs_RobotOutput Output(int id, long long k) {
  formation_msgs_RobotOutput o{};
  o.robot_id = id;
  o.step = k;
  o.centre_x_m = 1.0;
  o.centre_y_m = 2.0;
  return o;
}

// Steps 0..last with every robot answering every tick.
RunView AnsweredRun(int n, long long last) {
  RunView v;
  v.world = "running";
  for (long long k = 0; k <= last; ++k) {
    Tick t = MakeTick(k, n);
    ApplyTick(v, t.msg);
    for (int id = 1; id <= n; ++id) ApplyOutput(v, Output(id, k));
  }
  return v;
}

TEST(SceneView, MalfunctionIsLeftEvenAfterTheRobotDisposesAndGoes) {
  RunView v = AnsweredRun(4, 10);
  Tick t = MakeTick(11, 4, {4});  // robot 4 answered 10, removed at 11
  ApplyTick(v, t.msg);
  EXPECT_EQ(v.robots[4].status, RobotStatus::kLeft);
  OutputGone(v, 4);  // it disposes its output and exits (no liveliness loss)
  for (long long k = 12; k < 20; ++k) ApplyTick(v, MakeTick(k, 4, {4}).msg);
  EXPECT_EQ(v.robots[4].status, RobotStatus::kLeft);
  for (int id = 1; id <= 3; ++id) EXPECT_EQ(v.robots[id].status, RobotStatus::kActive);
}

TEST(SceneView, KilledRobotIsLostWhicheverNoticeComesFirst) {
  // Liveliness first: lost once the run goes on.
  RunView a = AnsweredRun(4, 10);
  ApplyTick(a, MakeTick(11, 4).msg);  // robot 3 never answers 11
  WriterLost(a, 3);
  EXPECT_EQ(a.robots[3].status, RobotStatus::kActive);  // not yet: the run may be ending
  ApplyTick(a, MakeTick(12, 4, {3}).msg);
  EXPECT_EQ(a.robots[3].status, RobotStatus::kLost);
  // The world's verdict first (it gave up on robot 3 before this bridge
  // noticed): left for a moment, lost once the liveliness loss comes.
  RunView b = AnsweredRun(4, 10);
  ApplyTick(b, MakeTick(11, 4).msg);
  ApplyTick(b, MakeTick(12, 4, {3}).msg);
  WriterLost(b, 3);
  ApplyTick(b, MakeTick(13, 4, {3}).msg);
  EXPECT_EQ(b.robots[3].status, RobotStatus::kLost);
  // Its output disposed before the world's verdict: lost at the verdict.
  RunView d = AnsweredRun(4, 10);
  ApplyTick(d, MakeTick(11, 4).msg);
  d.world = "gone";  // (not waiting any more: OutputGone alone does not decide)
  OutputGone(d, 3);
  d.world = "running";
  ApplyTick(d, MakeTick(12, 4, {3}).msg);
  EXPECT_EQ(d.robots[3].status, RobotStatus::kLost);
  // Disposed while the world waits for its answer: lost at once.
  RunView c = AnsweredRun(4, 10);
  ApplyTick(c, MakeTick(11, 4).msg);
  OutputGone(c, 3);
  EXPECT_EQ(c.robots[3].status, RobotStatus::kLost);
  EXPECT_EQ(c.robots[1].status, RobotStatus::kActive);
}

TEST(SceneView, NormalEndMarksNobody) {
  RunView v = AnsweredRun(4, 99);  // every robot answered the last tick, then goes
  for (int id = 1; id <= 4; ++id) {
    OutputGone(v, id);
    WriterLost(v, id);
  }
  v.world = "gone";
  for (int id = 1; id <= 4; ++id) EXPECT_EQ(v.robots[id].status, RobotStatus::kActive);
  const Json j = ViewStateJson(v);
  EXPECT_EQ(j["counts"]["active"], 4);
  EXPECT_EQ(j["counts"]["lost"], 0);
}

// k_sk r (r^2 - alpha^2) = k_r q^2 / (4 r^2) sum_{j=1}^{N-1} csc(pi j / N)
double Balance(double r, double alpha, double k_sk, double k_r, double q, int n) {
  double s = 0;
  for (int j = 1; j < n; ++j) s += 1.0 / std::sin(std::numbers::pi * j / n);
  return k_sk * r * (r * r - alpha * alpha) - k_r * q * q * s / (4 * r * r);
}

TEST(SceneView, RStarBalancesTheForcesAndFollowsTheActiveCount) {
  RunView v = AnsweredRun(4, 3);
  formation_msgs_Mission m{};
  m.alpha_m = 3.0;
  m.k_sk = 100.0;
  m.k_r = 1000.0;
  ApplyMission(v, m);
  const double r4 = v.r_star_m;
  EXPECT_GT(r4, m.alpha_m);
  EXPECT_NEAR(Balance(r4, 3.0, 100.0, 1000.0, 1.0, 4) / (100.0 * r4 * r4 * r4), 0.0, 1e-6);
  ApplyTick(v, MakeTick(4, 4, {4}).msg);  // one robot leaves: a triangle
  const double r3 = v.r_star_m;
  EXPECT_NEAR(Balance(r3, 3.0, 100.0, 1000.0, 1.0, 3) / (100.0 * r3 * r3 * r3), 0.0, 1e-6);
  EXPECT_LT(r3, r4);  // less repulsion with fewer peers
}

TEST(SceneView, InfluenceOutlineIsAtTheInfluenceDistance) {
  formation_msgs_Obstacle rect{};
  rect.shape = 0;
  rect.centre_x_m = 16.0;
  rect.centre_y_m = 19.4;
  rect.half_x_m = 3.0;
  rect.half_y_m = 2.0;
  rect.influence_m = 1.5;
  // Four quarter circles of 8 + 1 points each (a loop over an empty
  // outline would pass the distance checks below): the outline reaches the
  // grown rectangle's extremes on every side.
  const auto outline = InfluenceOutline(rect, 8);
  ASSERT_EQ(outline.size(), 4u * 9u);
  double x_lo = 1e9, x_hi = -1e9, y_lo = 1e9, y_hi = -1e9;
  for (const auto& p : outline) {
    // distance from the rectangle's boundary (outside)
    const double dx = std::max(std::abs(p[0] - 16.0) - 3.0, 0.0);
    const double dy = std::max(std::abs(p[1] - 19.4) - 2.0, 0.0);
    EXPECT_NEAR(std::hypot(dx, dy), 1.5, 1e-9);
    x_lo = std::min(x_lo, p[0]), x_hi = std::max(x_hi, p[0]);
    y_lo = std::min(y_lo, p[1]), y_hi = std::max(y_hi, p[1]);
  }
  EXPECT_NEAR(x_lo, 16.0 - 4.5, 1e-9);
  EXPECT_NEAR(x_hi, 16.0 + 4.5, 1e-9);
  EXPECT_NEAR(y_lo, 19.4 - 3.5, 1e-9);
  EXPECT_NEAR(y_hi, 19.4 + 3.5, 1e-9);
  formation_msgs_Obstacle circle{};
  circle.shape = 1;
  circle.radius_m = 2.0;
  circle.influence_m = 0.5;
  const auto ring = InfluenceOutline(circle, 8);
  ASSERT_EQ(ring.size(), 4u * 8u);
  double angle_sum = 0.0;  // successive points turn once around the centre
  for (size_t i = 0; i < ring.size(); ++i) {
    const auto& p = ring[i];
    const auto& q = ring[(i + 1) % ring.size()];
    EXPECT_NEAR(std::hypot(p[0], p[1]), 2.5, 1e-9);
    angle_sum += std::atan2(p[0] * q[1] - p[1] * q[0], p[0] * q[0] + p[1] * q[1]);
  }
  EXPECT_NEAR(angle_sum, 2.0 * std::numbers::pi, 1e-9);
}

TEST(SceneView, NonFiniteValuesNeverReachTheScene) {
  RunView v = AnsweredRun(2, 1);
  Tick t = MakeTick(2, 2);
  t.poses[0].x_m = std::nan("");
  t.msg.robots._buffer = t.poses.data();
  ApplyTick(v, t.msg);
  const std::string scene = RobotsScene(v).dump();
  EXPECT_EQ(scene.find("null"), std::string::npos) << scene;
}

TEST(SceneView, FootprintsThatOverlapAreInContact) {
  // Robots 1, 2, 3 at x = 1, 2, 3 m (MakeTick): with r = 0.6 m the pairs
  // 1 apart overlap (gap 1 - 1.2 < 0), 1-3 (2 m apart) do not.
  RunView v;
  Tick t = MakeTick(0, 3);
  ApplyTick(v, t.msg);
  EXPECT_EQ(v.contacts_now, 0);  // no footprint: nothing measured
  v.footprint_radius_m = 0.6;
  ApplyTick(v, t.msg);
  EXPECT_EQ(v.contacts_now, 2);
  for (int id : {1, 2, 3}) EXPECT_TRUE(v.robots[id].in_contact) << id;
  // r = 0.45 m: no pair overlaps; an obstacle around x = 3 holds robot 3.
  v.footprint_radius_m = 0.45;
  formation_msgs_Obstacle o{};
  o.shape = 1;
  o.centre_x_m = 3.0;
  o.centre_y_m = 0.9;
  o.radius_m = 0.5;  // robot 3 0.4 m outside its boundary: less than r
  formation_msgs_ObstacleSet set{};
  set.obstacles._buffer = &o;
  set.obstacles._length = set.obstacles._maximum = 1;
  ApplyObstacles(v, set);
  EXPECT_EQ(v.contacts_now, 1);
  EXPECT_FALSE(v.robots[1].in_contact);
  EXPECT_FALSE(v.robots[2].in_contact);
  EXPECT_TRUE(v.robots[3].in_contact);
  const Json state = ViewStateJson(v);
  EXPECT_EQ(state["contacts_now"], 1);
  EXPECT_EQ(state["footprint_radius_m"], 0.45);
  EXPECT_EQ(state["robots"]["in_contact"], Json::array({false, false, true}));
  // A robot the world made inactive touches nothing.
  Tick gone = MakeTick(1, 3, {3});
  ApplyTick(v, gone.msg);
  EXPECT_EQ(v.contacts_now, 0);
}

TEST(SceneView, FootprintOutlineAndHeadingMarkAreToScale) {
  // Robot 1 at (1, 0) heading 30 degrees, footprint r = 0.4 m: the outline
  // points lie at r from the robot, the heading mark runs from the robot to
  // the rim along its heading.
  RunView v;
  Tick t = MakeTick(0, 1);
  t.poses[0].theta_rad = std::numbers::pi / 6;
  t.msg.robots._buffer = t.poses.data();
  v.footprint_radius_m = 0.4;
  ApplyTick(v, t.msg);
  const Json scene = RobotsScene(v);
  ASSERT_EQ(scene["entities"].size(), 1u);
  const Json& lines = scene["entities"][0]["lines"];
  ASSERT_EQ(lines.size(), 2u);
  const Json& outline = lines[0];
  EXPECT_EQ(outline["type"], 1);  // a line loop
  ASSERT_GE(outline["points"].size(), 16u);
  for (const Json& p : outline["points"]) {
    EXPECT_NEAR(std::hypot(p["x"].get<double>() - 1.0, p["y"].get<double>()), 0.4, 1e-12);
  }
  const Json& mark = lines[1]["points"];
  ASSERT_EQ(mark.size(), 2u);
  EXPECT_DOUBLE_EQ(mark[0]["x"].get<double>(), 1.0);
  EXPECT_NEAR(mark[1]["x"].get<double>(), 1.0 + 0.4 * std::cos(std::numbers::pi / 6), 1e-12);
  EXPECT_NEAR(mark[1]["y"].get<double>(), 0.4 * std::sin(std::numbers::pi / 6), 1e-12);
  // The disc's diameter is 2 r.
  EXPECT_DOUBLE_EQ(scene["entities"][0]["cylinders"][0]["size"]["x"].get<double>(), 0.8);
  // Without a footprint: no outline, the fixed-size box and arrow.
  v.footprint_radius_m = 0.0;
  const Json plain = RobotsScene(v);
  EXPECT_TRUE(plain["entities"][0]["lines"].empty());
  EXPECT_EQ(plain["entities"][0]["arrows"].size(), 1u);
}

// A square of 4 agents about the centre (1, 2) at radius `radius`, the
// first one turned by `turn` rad.
RunView SquareRun(double radius, double turn) {
  RunView v = AnsweredRun(4, 0);
  for (int id = 1; id <= 4; ++id) {
    const double a = std::numbers::pi / 2 * (id - 1) + (id == 1 ? turn : 0.0);
    formation_msgs_RobotOutput o = Output(id, 0);
    o.nav_x_m = 1.0 + radius * std::cos(a);
    o.nav_y_m = 2.0 + radius * std::sin(a);
    ApplyOutput(v, o);
  }
  return v;
}

TEST(SceneView, FormationErrorsMeasureTheAgentsAgainstTheRStarPolygon) {
  RunView v = SquareRun(2.0, 0.0);
  EXPECT_FALSE(MeasureFormation(v).known);  // no mission: no r*
  v.r_star_m = 2.0;
  FormationErrors e = MeasureFormation(v);
  ASSERT_TRUE(e.known);
  EXPECT_NEAR(e.radius_m, 0.0, 1e-12);
  EXPECT_NEAR(e.gap_rad, 0.0, 1e-12);
  // Radius 2.5 against r* = 2: every agent 0.5 m off; agent 1 turned by
  // 0.1 rad: its two gaps are pi/2 +- 0.1.
  v = SquareRun(2.5, 0.1);
  v.r_star_m = 2.0;
  e = MeasureFormation(v);
  EXPECT_NEAR(e.radius_m, 0.5, 1e-12);
  EXPECT_NEAR(e.gap_rad, 0.1, 1e-12);
  const Json state = ViewStateJson(v);
  EXPECT_NEAR(state["formation_errors"]["radius_m"].get<double>(), 0.5, 1e-12);
}

TEST(RunHistory, KeepsTheWholeRunWithinItsBound) {
  // 4 robots, 100 000 ticks (1000 s at 0.01 s): the history stays within
  // its budget and its samples count, starts at the first tick and ends at
  // the last one, and its samples are in time order.
  HistoryParams p;
  p.max_values = 20000;
  p.max_points = 1000;
  RunHistory h(p);
  RunView v;
  v.world = "running";
  std::size_t most_values = 0;
  for (long long k = 0; k < 100000; ++k) {
    Tick t = MakeTick(k, 4);
    ApplyTick(v, t.msg);
    h.Add(v);
    for (int id = 1; id <= 4; ++id) ApplyOutput(v, Output(id, k));
    most_values = std::max(most_values, h.values());
  }
  const std::size_t per_point = 3 + 4 * (2 + 7);
  EXPECT_EQ(h.capacity(), std::min<std::size_t>(1000, 20000 / per_point));
  EXPECT_LE(h.points(), h.capacity());
  EXPECT_GE(h.points(), h.capacity() / 2);  // thinning halves, no more
  EXPECT_LE(most_values, p.max_values);
  EXPECT_GT(h.thinned(), 0);
  EXPECT_DOUBLE_EQ(h.first_time_s(), 0.0);
  const Json j = h.ToJson();
  const Json& t = j["t_s"];
  ASSERT_EQ(t.size(), h.points());
  for (std::size_t i = 1; i < t.size(); ++i) EXPECT_LT(t[i - 1], t[i]);
  // The last sample is at most one spacing before the last tick.
  EXPECT_GE(h.last_time_s(), 999.99 - h.spacing_s() - 1e-9);
  // Every robot's series as long as the time axis; robot 3's trail is its
  // pose (x = 3 m in MakeTick).
  ASSERT_EQ(j["robots"].size(), 4u);
  for (const Json& r : j["robots"]) {
    EXPECT_EQ(r["x_m"].size(), t.size());
    EXPECT_EQ(r["rho_e_m"].size(), t.size());
  }
  EXPECT_EQ(j["robots"][2]["x_m"][t.size() / 2], 3.0);
}

TEST(RunHistory, ManyRobotsShareTheBudgetAndOnlyTheFirstArePlotted) {
  HistoryParams p;
  p.max_values = 50000;
  p.plot_robots = 16;
  RunHistory h(p);
  RunView v;
  for (long long k = 0; k < 3000; ++k) {
    Tick t = MakeTick(k, 1000);
    ApplyTick(v, t.msg);
    h.Add(v);
  }
  EXPECT_LE(h.values(), std::max(p.max_values, p.min_points * (3 + 1000 * 2 + 16 * 7)));
  EXPECT_EQ(h.capacity(), std::max<std::size_t>(p.min_points, 50000 / (3 + 2000 + 112)));
  const Json j = h.ToJson();
  ASSERT_EQ(j["robots"].size(), 1000u);
  EXPECT_TRUE(j["robots"][15].contains("rho_e_m"));
  EXPECT_FALSE(j["robots"][16].contains("rho_e_m"));
}

TEST(RunHistory, ANewRunStartsANewHistoryAndLateRobotsAreUnknownBefore) {
  RunHistory h;
  RunView v;
  for (long long k = 0; k < 10; ++k) {
    Tick t = MakeTick(k, 2);
    ApplyTick(v, t.msg);
    EXPECT_TRUE(h.Add(v));
    EXPECT_FALSE(h.Add(v));  // the same step twice: one sample
  }
  Tick t3 = MakeTick(10, 3);  // robot 3 appears
  ApplyTick(v, t3.msg);
  h.Add(v);
  Json j = h.ToJson();
  ASSERT_EQ(j["robots"].size(), 3u);
  EXPECT_TRUE(j["robots"][2]["x_m"][0].is_null());
  EXPECT_EQ(j["robots"][2]["x_m"][10], 3.0);
  EXPECT_TRUE(j["radius_error_m"][0].is_null());  // no r*: unknown
  // Time goes back: a new run.
  RunView w;
  Tick t0 = MakeTick(0, 2);
  ApplyTick(w, t0.msg);
  h.Add(w);
  EXPECT_EQ(h.points(), 1u);
  EXPECT_EQ(h.ToJson()["robots"].size(), 2u);
}

}  // namespace
}  // namespace formation::spy::scene
