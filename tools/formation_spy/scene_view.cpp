#include "scene_view.hpp"

#include <cmath>
#include <numbers>

#include "formation/contacts.hpp"
#include "formation/metrics.hpp"
#include "formation/navigation.hpp"

namespace formation::spy::scene {
namespace {

constexpr double kPi = std::numbers::pi;

struct Rgba {
  double r, g, b, a;
};
// Tracking modes (RobotOutput.mode) and statuses; the page uses the same.
constexpr Rgba kForward{0.18, 0.49, 0.20, 1.0};  // #2e7d32
constexpr Rgba kReverse{0.94, 0.42, 0.00, 1.0};  // #ef6c00
constexpr Rgba kHeading{0.08, 0.40, 0.75, 1.0};  // #1565c0
constexpr Rgba kLeft{0.62, 0.62, 0.62, 1.0};     // #9e9e9e
constexpr Rgba kLost{0.83, 0.18, 0.18, 1.0};     // #d32f2f
constexpr Rgba kAgent{0.42, 0.11, 0.60, 0.9};    // #6a1b9a
constexpr Rgba kCentre{0.0, 0.0, 0.0, 1.0};
constexpr Rgba kRStar{0.0, 0.54, 0.48, 1.0};      // #00897b
constexpr Rgba kObstacle{0.33, 0.43, 0.48, 1.0};  // #546e7a
constexpr Rgba kInfluence{0.33, 0.43, 0.48, 0.5};
constexpr Rgba kBody{0.5, 0.5, 0.5, 0.25};       // a robot's footprint
constexpr Rgba kContact{0.83, 0.18, 0.18, 0.6};  // a footprint in contact

Json Color(const Rgba& c) {
  return {{"r", c.r}, {"g", c.g}, {"b", c.b}, {"a", c.a}};
}
Json Vec3(double x, double y, double z) {
  return {{"x", x}, {"y", y}, {"z", z}};
}
Json Pose(double x, double y, double z, double yaw) {
  return {{"position", Vec3(x, y, z)},
          {"orientation",
           {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(yaw / 2)}, {"w", std::cos(yaw / 2)}}}};
}
Json Time(double t_s) {
  const double ns = std::max(0.0, std::round(t_s * 1e9));
  const auto total = static_cast<long long>(ns);
  return {{"sec", total / 1000000000LL}, {"nsec", total % 1000000000LL}};
}
// Non-finite numbers (a NaN that passed no check) become 0 in the scene.
double F(double v) {
  return std::isfinite(v) ? v : 0.0;
}

Json Entity(const RunView& v, const std::string& id) {
  Json e;
  e["timestamp"] = Time(v.time_s);
  e["frame_id"] = "world";
  e["id"] = id;
  e["lifetime"] = {{"sec", 0}, {"nsec", 0}};
  e["frame_locked"] = false;
  e["metadata"] = Json::array();
  for (const char* k :
       {"arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"})
    e[k] = Json::array();
  return e;
}

Json Update(Json entities) {
  Json u;
  u["deletions"] = Json::array();
  u["entities"] = std::move(entities);
  return u;
}

Json Arrow(double x, double y, double z, double yaw, double length, const Rgba& c) {
  return {{"pose", Pose(x, y, z, yaw)},      {"shaft_length", length * 0.7},
          {"shaft_diameter", length * 0.12}, {"head_length", length * 0.3},
          {"head_diameter", length * 0.3},   {"color", Color(c)}};
}

Json Line(int type, const std::vector<std::array<double, 2>>& pts, double z, double thickness,
          const Rgba& c) {
  Json points = Json::array();
  for (const auto& p : pts) points.push_back(Vec3(F(p[0]), F(p[1]), z));
  return {{"type", type},  // 0 line strip, 1 line loop, 2 line list
          {"pose", Pose(0, 0, 0, 0)},
          {"thickness", thickness},
          {"scale_invariant", false},
          {"points", points},
          {"color", Color(c)},
          {"colors", Json::array()},
          {"indices", Json::array()}};
}

Json Text(double x, double y, double z, const std::string& text, const Rgba& c) {
  return {{"pose", Pose(x, y, z, 0)}, {"billboard", true}, {"font_size", 14.0},
          {"scale_invariant", true},  {"color", Color(c)}, {"text", text}};
}

const Rgba& RobotColour(const RobotView& r) {
  if (r.status == RobotStatus::kLost) return kLost;
  if (r.status == RobotStatus::kLeft) return kLeft;
  if (!r.has_output) return kHeading;
  switch (r.output.mode) {
    case 0:
      return kForward;
    case 1:
      return kReverse;
    default:
      return kHeading;
  }
}

std::vector<std::array<double, 2>> Circle(double cx, double cy, double r, int n) {
  std::vector<std::array<double, 2>> pts;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n;
    pts.push_back({cx + r * std::cos(a), cy + r * std::sin(a)});
  }
  return pts;
}

// ---- JSON Schema helpers ----------------------------------------------------

Json Num() {
  return {{"type", "number"}};
}
Json Int() {
  return {{"type", "integer"}};
}
Json Str() {
  return {{"type", "string"}};
}
Json Bool() {
  return {{"type", "boolean"}};
}
Json Arr(Json items) {
  return {{"type", "array"}, {"items", std::move(items)}};
}
Json Obj(std::initializer_list<std::pair<const char*, Json>> props) {
  Json p = Json::object();
  for (const auto& [k, s] : props) p[k] = s;
  return {{"type", "object"}, {"properties", p}};
}
Json SchemaTime() {
  return Obj({{"sec", Int()}, {"nsec", Int()}});
}
Json SchemaVec3() {
  return Obj({{"x", Num()}, {"y", Num()}, {"z", Num()}});
}
Json SchemaQuat() {
  return Obj({{"x", Num()}, {"y", Num()}, {"z", Num()}, {"w", Num()}});
}
Json SchemaPose() {
  return Obj({{"position", SchemaVec3()}, {"orientation", SchemaQuat()}});
}
Json SchemaColor() {
  return Obj({{"r", Num()}, {"g", Num()}, {"b", Num()}, {"a", Num()}});
}

}  // namespace

const char* StatusName(RobotStatus s) {
  switch (s) {
    case RobotStatus::kActive:
      return "active";
    case RobotStatus::kLeft:
      return "left";
    case RobotStatus::kLost:
      return "lost";
  }
  return "?";
}

void ApplyTick(RunView& v, const formation_msgs_WorldTick& tick) {
  v.has_tick = true;
  v.step = tick.step;
  v.time_s = tick.time_s;
  for (auto& [id, r] : v.robots) r.in_tick = false;
  for (uint32_t i = 0; i < tick.robots._length; ++i) {
    const formation_msgs_RobotPose& p = tick.robots._buffer[i];
    RobotView& r = v.robots[p.robot_id];
    r.robot_id = p.robot_id;
    r.in_tick = true;
    r.pose = p;
    if (!p.active && r.status == RobotStatus::kActive) {
      // Removed by the world: a robot whose writer had lost liveliness or
      // whose output was already gone had stopped before (lost); one with a
      // live output was told to leave (a scheduled malfunction). Which
      // outputs arrived is not used: best-effort reading may miss some.
      const bool stopped = r.lost_pending_step >= 0 || (r.has_output && !r.output_alive);
      r.status = stopped ? RobotStatus::kLost : RobotStatus::kLeft;
      r.lost_pending_step = -1;
    }
  }
  for (auto& [id, r] : v.robots) {
    if (r.lost_pending_step >= 0 && tick.step > r.lost_pending_step) {
      r.status = RobotStatus::kLost;  // the run went on without it
      r.lost_pending_step = -1;
    }
  }
  UpdateRStar(v);
  UpdateContacts(v);
}

void UpdateContacts(RunView& v) {
  v.contacts_now = 0;
  for (auto& [id, r] : v.robots) r.in_contact = false;
  const double radius = v.footprint_radius_m;
  if (!(radius > 0.0)) return;
  auto counts = [](const RobotView& r) { return r.in_tick && r.pose.active; };
  auto position = [](const RobotView& r) { return Vec2(F(r.pose.x_m), F(r.pose.y_m)); };
  for (auto a = v.robots.begin(); a != v.robots.end(); ++a) {
    if (!counts(a->second)) continue;
    for (auto b = std::next(a); b != v.robots.end(); ++b) {
      if (!counts(b->second)) continue;
      if (FootprintGap(position(a->second), position(b->second), radius) < 0.0) {
        a->second.in_contact = b->second.in_contact = true;
        ++v.contacts_now;
      }
    }
    for (const formation_msgs_Obstacle& m : v.obstacles) {
      Obstacle o;
      o.shape = m.shape == 1 ? ObstacleShape::kCircle : ObstacleShape::kRectangle;
      o.centre_m = Vec2(F(m.centre_x_m), F(m.centre_y_m));
      o.half_extent_m = Vec2(F(m.half_x_m), F(m.half_y_m));
      o.radius_m = F(m.radius_m);
      if (FootprintClearance(o, position(a->second), radius) < 0.0) {
        a->second.in_contact = true;
        ++v.contacts_now;
      }
    }
  }
}

void ApplyOutput(RunView& v, const formation_msgs_RobotOutput& out) {
  RobotView& r = v.robots[out.robot_id];
  r.robot_id = out.robot_id;
  r.has_output = true;
  r.output = out;
  r.output_alive = true;
}

void OutputGone(RunView& v, int robot_id) {
  auto it = v.robots.find(robot_id);
  if (it == v.robots.end()) return;
  RobotView& r = it->second;
  r.output_alive = false;
  const bool listed_active = r.in_tick && r.pose.active;
  const bool owes_answer = !r.has_output || r.output.step < v.step;
  if (listed_active && owes_answer && v.world == "running") r.status = RobotStatus::kLost;
}

void WriterLost(RunView& v, int robot_id) {
  auto it = v.robots.find(robot_id);
  // Also for a robot marked left: the world may have given up on a killed
  // robot before this notice came. A robot that leaves as told exits at
  // once, and a writer deleted while alive is no liveliness loss.
  if (it != v.robots.end() && it->second.status != RobotStatus::kLost)
    it->second.lost_pending_step = v.step;
}

void ApplyMission(RunView& v, const formation_msgs_Mission& m) {
  v.has_mission = true;
  v.mission = m;
  v.mission.waypoints = {};
  v.waypoints.clear();
  for (uint32_t i = 0; i < m.waypoints._length; ++i)
    v.waypoints.push_back({m.waypoints._buffer[i].x_m, m.waypoints._buffer[i].y_m});
  UpdateRStar(v);
}

void UpdateRStar(RunView& v) {
  v.r_star_m = 0.0;
  if (!v.has_mission) return;
  const formation_msgs_Mission& m = v.mission;
  int n = 0;
  for (const auto& [id, r] : v.robots) n += (r.in_tick && r.pose.active) ? 1 : 0;
  FormationParams f;
  f.alpha_m = m.alpha_m;
  f.k_sk = m.k_sk;
  f.k_r = m.k_r;
  if (n >= 2 && std::isfinite(m.alpha_m) && m.alpha_m > 0 && m.k_sk > 0 && m.k_r >= 0 &&
      std::isfinite(v.charge_C)) {
    const double r = EquilibriumRadius(f, v.charge_C, n);
    v.r_star_m = std::isfinite(r) ? r : 0.0;
  }
}

void ApplyObstacles(RunView& v, const formation_msgs_ObstacleSet& s) {
  v.has_obstacles = true;
  v.obstacles.assign(s.obstacles._buffer, s.obstacles._buffer + s.obstacles._length);
  UpdateContacts(v);
}

bool Centre(const RunView& v, double& x_m, double& y_m) {
  double sx = 0, sy = 0;
  int n = 0;
  for (const auto& [id, r] : v.robots) {
    if (!r.has_output || r.status != RobotStatus::kActive) continue;
    if (!std::isfinite(r.output.centre_x_m) || !std::isfinite(r.output.centre_y_m)) continue;
    sx += r.output.centre_x_m;
    sy += r.output.centre_y_m;
    ++n;
  }
  if (n == 0) return false;
  x_m = sx / n;
  y_m = sy / n;
  return true;
}

bool ExtendCentrePath(RunView& v, double spacing_m, std::size_t max_points) {
  double x, y;
  if (!Centre(v, x, y)) return false;
  if (!v.centre_path.empty()) {
    const auto& last = v.centre_path.back();
    if (std::hypot(x - last[0], y - last[1]) < spacing_m) return false;
  }
  v.centre_path.push_back({x, y});
  if (v.centre_path.size() > max_points) {
    std::vector<std::array<double, 2>> kept;
    for (std::size_t i = 0; i < v.centre_path.size(); i += 2) kept.push_back(v.centre_path[i]);
    kept.push_back(v.centre_path.back());
    v.centre_path.swap(kept);
  }
  return true;
}

FormationErrors MeasureFormation(const RunView& v) {
  FormationErrors e;
  double cx, cy;
  if (!(v.r_star_m > 0.0) || !Centre(v, cx, cy)) return e;
  std::vector<PeerState> team;
  for (const auto& [id, r] : v.robots) {
    if (!r.has_output || r.status != RobotStatus::kActive || !r.in_tick || !r.pose.active) continue;
    PeerState p;
    p.robot_id = id;
    p.p_m = Vec2(r.output.nav_x_m, r.output.nav_y_m);
    team.push_back(p);
  }
  if (team.size() < 2) return e;
  std::vector<double> scratch;
  const FormationShape shape = MeasureShape(v.r_star_m, team, Vec2(cx, cy), scratch);
  e.known = true;
  e.radius_m = shape.max_radius_error_m;
  e.gap_rad = shape.max_gap_error_rad;
  return e;
}

Json ViewStateJson(const RunView& v) {
  Json j;
  j["step"] = v.step;
  j["time_s"] = v.time_s;
  j["real_time_factor"] = v.real_time_factor;
  j["world"] = v.world;
  j["r_star_m"] = v.r_star_m;
  j["alpha_m"] = v.has_mission ? Json(F(v.mission.alpha_m)) : Json(nullptr);
  double cx, cy;
  j["centre"] = Centre(v, cx, cy) ? Json{{"x_m", cx}, {"y_m", cy}} : Json(nullptr);
  Json ids = Json::array(), status = Json::array(), x = Json::array(), y = Json::array(),
       th = Json::array(), mode = Json::array(), nx = Json::array(), ny = Json::array(),
       rx = Json::array(), ry = Json::array(), rth = Json::array(), rho = Json::array(),
       phi = Json::array(), the = Json::array(), ostep = Json::array(), contact = Json::array(),
       speed = Json::array(), yaw_rate = Json::array(), tau_l = Json::array(),
       tau_r = Json::array();
  int counts[3] = {0, 0, 0};
  for (const auto& [id, r] : v.robots) {
    ids.push_back(id);
    contact.push_back(r.in_contact);
    status.push_back(StatusName(r.status));
    ++counts[static_cast<int>(r.status)];
    x.push_back(F(r.pose.x_m));
    y.push_back(F(r.pose.y_m));
    th.push_back(F(r.pose.theta_rad));
    speed.push_back(F(r.pose.v_mps));
    yaw_rate.push_back(F(r.pose.omega_radps));
    const formation_msgs_RobotOutput& o = r.output;
    mode.push_back(r.has_output ? Json(static_cast<int>(o.mode)) : Json(nullptr));
    auto opt = [&](double d) { return r.has_output ? Json(F(d)) : Json(nullptr); };
    nx.push_back(opt(o.nav_x_m));
    ny.push_back(opt(o.nav_y_m));
    rx.push_back(opt(o.ref_x_m));
    ry.push_back(opt(o.ref_y_m));
    rth.push_back(opt(o.ref_theta_rad));
    rho.push_back(opt(o.rho_e_m));
    phi.push_back(opt(o.phi_e_rad));
    the.push_back(opt(o.theta_e_rad));
    tau_l.push_back(opt(o.tau_left_Nm));
    tau_r.push_back(opt(o.tau_right_Nm));
    ostep.push_back(r.has_output ? Json(o.step) : Json(nullptr));
  }
  j["robots"] = {{"robot_id", ids},  {"status", status},     {"x_m", x},
                 {"y_m", y},         {"theta_rad", th},      {"mode", mode},
                 {"nav_x_m", nx},    {"nav_y_m", ny},        {"ref_x_m", rx},
                 {"ref_y_m", ry},    {"ref_theta_rad", rth}, {"rho_e_m", rho},
                 {"phi_e_rad", phi}, {"theta_e_rad", the},   {"output_step", ostep}};
  j["robots"]["in_contact"] = contact;
  j["robots"]["v_mps"] = speed;
  j["robots"]["omega_radps"] = yaw_rate;
  j["robots"]["tau_left_Nm"] = tau_l;
  j["robots"]["tau_right_Nm"] = tau_r;
  const FormationErrors fe = MeasureFormation(v);
  j["formation_errors"] =
      fe.known ? Json{{"radius_m", F(fe.radius_m)}, {"gap_rad", F(fe.gap_rad)}} : Json(nullptr);
  j["counts"] = {{"active", counts[0]}, {"left", counts[1]}, {"lost", counts[2]}};
  j["footprint_radius_m"] = v.footprint_radius_m > 0.0 ? Json(v.footprint_radius_m) : Json(nullptr);
  j["contacts_now"] = v.contacts_now;
  j["rejected"] = v.rejected;
  return j;
}

Json CentrePathJson(const RunView& v) {
  Json pts = Json::array();
  for (const auto& p : v.centre_path) pts.push_back({p[0], p[1]});
  return {{"points", pts}};
}

Json RobotsScene(const RunView& v) {
  Json entities = Json::array();
  for (const auto& [id, r] : v.robots) {
    if (!r.in_tick) continue;
    Json e = Entity(v, "robot_" + std::to_string(id));
    const Rgba& c = RobotColour(r);
    const double x = F(r.pose.x_m), y = F(r.pose.y_m), th = F(r.pose.theta_rad);
    const double radius = v.footprint_radius_m;
    if (radius > 0.0) {
      // The body to scale: a flat disc of the footprint radius (red while in
      // contact), its outline in the robot's colour, a heading mark from the
      // centre to the rim and a box and arrow inside it.
      const double d = 2.0 * radius;
      e["cylinders"].push_back({{"pose", Pose(x, y, 0.01, 0)},
                                {"size", Vec3(d, d, 0.02)},
                                {"bottom_scale", 1.0},
                                {"top_scale", 1.0},
                                {"color", Color(r.in_contact ? kContact : kBody)}});
      const double thickness = std::max(0.02, 0.06 * radius);
      e["lines"].push_back(Line(1, Circle(x, y, radius, 48), 0.03, thickness, c));
      e["lines"].push_back(Line(0, {{x, y}, {x + radius * std::cos(th), y + radius * std::sin(th)}},
                                0.04, 1.5 * thickness, c));
      e["cubes"].push_back({{"pose", Pose(x, y, 0.1, th)},
                            {"size", Vec3(radius, 0.8 * radius, 0.2)},
                            {"color", Color(c)}});
      e["metadata"].push_back({{"key", "in_contact"}, {"value", r.in_contact ? "true" : "false"}});
      e["metadata"].push_back({{"key", "footprint_radius_m"}, {"value", Json(radius).dump()}});
    } else {
      e["cubes"].push_back(
          {{"pose", Pose(x, y, 0.1, th)}, {"size", Vec3(0.5, 0.4, 0.2)}, {"color", Color(c)}});
      e["arrows"].push_back(Arrow(x, y, 0.25, th, 0.8, c));
    }
    std::string label = "robot " + std::to_string(id);
    if (r.status != RobotStatus::kActive) label += std::string(" (") + StatusName(r.status) + ")";
    e["texts"].push_back(Text(x, y, 0.6, label, c));
    e["metadata"].push_back({{"key", "status"}, {"value", StatusName(r.status)}});
    entities.push_back(std::move(e));
  }
  return Update(std::move(entities));
}

Json AgentsScene(const RunView& v) {
  Json agents = Entity(v, "agents");
  Json refs = Entity(v, "references");
  for (const auto& [id, r] : v.robots) {
    if (!r.has_output || r.status != RobotStatus::kActive) continue;
    const formation_msgs_RobotOutput& o = r.output;
    agents["spheres"].push_back({{"pose", Pose(F(o.nav_x_m), F(o.nav_y_m), 0.15, 0)},
                                 {"size", Vec3(0.3, 0.3, 0.3)},
                                 {"color", Color(kAgent)}});
    refs["arrows"].push_back(
        Arrow(F(o.ref_x_m), F(o.ref_y_m), 0.05, F(o.ref_theta_rad), 0.5, RobotColour(r)));
  }
  return Update(Json::array({agents, refs}));
}

Json FormationScene(const RunView& v) {
  Json e = Entity(v, "formation");
  double cx, cy;
  if (Centre(v, cx, cy)) {
    e["spheres"].push_back({{"pose", Pose(cx, cy, 0.1, 0)},
                            {"size", Vec3(0.25, 0.25, 0.25)},
                            {"color", Color(kCentre)}});
    if (v.r_star_m > 0)
      e["lines"].push_back(Line(1, Circle(cx, cy, v.r_star_m, 96), 0.02, 0.04, kRStar));
  }
  if (v.centre_path.size() >= 2) e["lines"].push_back(Line(0, v.centre_path, 0.01, 0.03, kCentre));
  for (const auto& w : v.waypoints) {
    e["spheres"].push_back({{"pose", Pose(F(w[0]), F(w[1]), 0.05, 0)},
                            {"size", Vec3(0.12, 0.12, 0.12)},
                            {"color", Color(kRStar)}});
  }
  return Update(Json::array({e}));
}

std::vector<std::array<double, 2>> InfluenceOutline(const formation_msgs_Obstacle& o,
                                                    int points_per_quarter) {
  std::vector<std::array<double, 2>> pts;
  const double cx = F(o.centre_x_m), cy = F(o.centre_y_m), d = std::max(0.0, F(o.influence_m));
  if (o.shape == 1) return Circle(cx, cy, std::max(0.0, F(o.radius_m)) + d, 4 * points_per_quarter);
  const double hx = std::max(0.0, F(o.half_x_m)), hy = std::max(0.0, F(o.half_y_m));
  // A rectangle grown by d: straight sides and quarter circles of radius d at the corners.
  const double corner[4][2] = {{hx, hy}, {-hx, hy}, {-hx, -hy}, {hx, -hy}};
  for (int q = 0; q < 4; ++q) {
    for (int i = 0; i <= points_per_quarter; ++i) {
      const double a = kPi / 2 * (q + static_cast<double>(i) / points_per_quarter);
      pts.push_back({cx + corner[q][0] + d * std::cos(a), cy + corner[q][1] + d * std::sin(a)});
    }
  }
  return pts;
}

Json ObstaclesScene(const RunView& v) {
  Json entities = Json::array();
  for (const formation_msgs_Obstacle& o : v.obstacles) {
    Json e = Entity(v, "obstacle_" + std::to_string(o.id));
    const double cx = F(o.centre_x_m), cy = F(o.centre_y_m);
    if (o.shape == 1) {
      const double d = 2 * std::max(0.0, F(o.radius_m));
      e["cylinders"].push_back({{"pose", Pose(cx, cy, 0.25, 0)},
                                {"size", Vec3(d, d, 0.5)},
                                {"bottom_scale", 1.0},
                                {"top_scale", 1.0},
                                {"color", Color(kObstacle)}});
    } else {
      e["cubes"].push_back({{"pose", Pose(cx, cy, 0.25, 0)},
                            {"size", Vec3(2 * F(o.half_x_m), 2 * F(o.half_y_m), 0.5)},
                            {"color", Color(kObstacle)}});
    }
    e["lines"].push_back(Line(1, InfluenceOutline(o, 12), 0.01, 0.04, kInfluence));
    entities.push_back(std::move(e));
  }
  return Update(std::move(entities));
}

Json Transforms(const RunView& v) {
  Json tfs = Json::array();
  for (const auto& [id, r] : v.robots) {
    if (!r.in_tick) continue;
    const double th = F(r.pose.theta_rad);
    tfs.push_back(
        {{"timestamp", Time(v.time_s)},
         {"parent_frame_id", "world"},
         {"child_frame_id", "robot_" + std::to_string(id)},
         {"translation", Vec3(F(r.pose.x_m), F(r.pose.y_m), 0.0)},
         {"rotation", {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(th / 2)}, {"w", std::cos(th / 2)}}}});
  }
  return {{"transforms", tfs}};
}

std::string ViewStateSchema() {
  Json nums = Arr({{"type", {"number", "null"}}});
  Json robots = Obj({{"robot_id", Arr(Int())},
                     {"status", Arr({{"enum", {"active", "left", "lost"}}})},
                     {"x_m", nums},
                     {"y_m", nums},
                     {"theta_rad", nums},
                     {"mode", Arr({{"type", {"integer", "null"}}})},
                     {"nav_x_m", nums},
                     {"nav_y_m", nums},
                     {"ref_x_m", nums},
                     {"ref_y_m", nums},
                     {"ref_theta_rad", nums},
                     {"rho_e_m", nums},
                     {"phi_e_rad", nums},
                     {"theta_e_rad", nums},
                     {"output_step", Arr({{"type", {"integer", "null"}}})},
                     {"in_contact", Arr({{"type", "boolean"}})},
                     {"v_mps", nums},
                     {"omega_radps", nums},
                     {"tau_left_Nm", nums},
                     {"tau_right_Nm", nums}});
  Json s = Obj({{"step", Int()},
                {"time_s", Num()},
                {"real_time_factor", Num()},
                {"world", {{"enum", {"waiting", "running", "gone"}}}},
                {"r_star_m", Num()},
                {"alpha_m", {{"type", {"number", "null"}}}},
                {"centre", {{"type", {"object", "null"}}}},
                {"robots", robots},
                {"counts", Obj({{"active", Int()}, {"left", Int()}, {"lost", Int()}})},
                {"rejected", Int()},
                {"footprint_radius_m", {{"type", {"number", "null"}}}},
                {"contacts_now", Int()},
                {"formation_errors",
                 {{"type", {"object", "null"}},
                  {"properties", {{"radius_m", Num()}, {"gap_rad", Num()}}}}}});
  s["title"] = "formation_view.State";
  return s.dump();
}

std::string CentrePathSchema() {
  Json s = Obj({{"points", Arr(Arr(Num()))}});
  s["title"] = "formation_view.CentrePath";
  return s.dump();
}

std::string SceneUpdateSchema() {
  const Json color = SchemaColor(), pose = SchemaPose(), vec3 = SchemaVec3();
  Json arrow = Obj({{"pose", pose},
                    {"shaft_length", Num()},
                    {"shaft_diameter", Num()},
                    {"head_length", Num()},
                    {"head_diameter", Num()},
                    {"color", color}});
  Json cube = Obj({{"pose", pose}, {"size", vec3}, {"color", color}});
  Json cylinder = Obj({{"pose", pose},
                       {"size", vec3},
                       {"bottom_scale", Num()},
                       {"top_scale", Num()},
                       {"color", color}});
  Json line = Obj({{"type", Int()},
                   {"pose", pose},
                   {"thickness", Num()},
                   {"scale_invariant", Bool()},
                   {"points", Arr(vec3)},
                   {"color", color},
                   {"colors", Arr(color)},
                   {"indices", Arr(Int())}});
  Json text = Obj({{"pose", pose},
                   {"billboard", Bool()},
                   {"font_size", Num()},
                   {"scale_invariant", Bool()},
                   {"color", color},
                   {"text", Str()}});
  Json entity = Obj({{"timestamp", SchemaTime()},
                     {"frame_id", Str()},
                     {"id", Str()},
                     {"lifetime", SchemaTime()},
                     {"frame_locked", Bool()},
                     {"metadata", Arr(Obj({{"key", Str()}, {"value", Str()}}))},
                     {"arrows", Arr(arrow)},
                     {"cubes", Arr(cube)},
                     {"spheres", Arr(cube)},
                     {"cylinders", Arr(cylinder)},
                     {"lines", Arr(line)},
                     {"triangles", Arr(Json::object())},
                     {"texts", Arr(text)},
                     {"models", Arr(Json::object())}});
  Json deletion = Obj({{"timestamp", SchemaTime()}, {"type", Int()}, {"id", Str()}});
  Json s = Obj({{"deletions", Arr(deletion)}, {"entities", Arr(entity)}});
  s["title"] = "foxglove.SceneUpdate";
  return s.dump();
}

std::string FrameTransformsSchema() {
  Json tf = Obj({{"timestamp", SchemaTime()},
                 {"parent_frame_id", Str()},
                 {"child_frame_id", Str()},
                 {"translation", SchemaVec3()},
                 {"rotation", SchemaQuat()}});
  Json s = Obj({{"transforms", Arr(tf)}});
  s["title"] = "foxglove.FrameTransforms";
  return s.dump();
}

}  // namespace formation::spy::scene
