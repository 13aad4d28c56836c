#include "formation_io/scenario_file.hpp"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include "formation/law_registry.hpp"
#include "formation/robot_presets.hpp"
#include "formation/safety.hpp"
#include "formation_io/law_plugin.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

namespace formation::io {

ScenarioError::ScenarioError(const std::string& message) : std::runtime_error(Printable(message)) {}

namespace {

/// "SOURCE:LINE:COL: " of a yaml-cpp mark (lines and columns from 1).
std::string Where(const std::string& source, const YAML::Mark& mark) {
  std::ostringstream out;
  out << source;
  if (mark.line >= 0) out << ":" << mark.line + 1 << ":" << mark.column + 1;
  out << ": ";
  return out.str();
}

/// Walks the parser's events (each node once, aliases not expanded) and
/// throws on the first key that its mapping already has.
class DuplicateKeyCheck : public YAML::EventHandler {
 public:
  explicit DuplicateKeyCheck(const std::string& source) : source_(source) {}

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { Leaf(mark, "~", true); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { Leaf(mark, "*alias", false); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                const std::string& value) override {
    Leaf(mark, value, true);
  }
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    Open(false);
  }
  void OnSequenceEnd() override { Close(); }
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    Open(true);
  }
  void OnMapEnd() override { Close(); }

 private:
  struct Frame {
    bool map = false;
    bool expect_key = true;                 ///< map: the next node is a key
    long index = 0;                         ///< sequence: index of the next item
    std::string key;                        ///< map: the key of the value being read
    std::map<std::string, int> first_line;  ///< map: keys seen, line (from 1)
  };

  /// KEY path of `key` in the innermost mapping: robots[1].position_m.
  std::string Path(const std::string& key) const {
    std::string path;
    for (size_t i = 0; i + 1 < stack_.size(); ++i) {
      const Frame& f = stack_[i];
      if (f.map) {
        path += (path.empty() ? "" : ".") + f.key;
      } else {
        path += "[" + std::to_string(f.index) + "]";
      }
    }
    return path + (path.empty() ? "" : ".") + key;
  }

  void Leaf(const YAML::Mark& mark, const std::string& text, bool plain_key) {
    if (stack_.empty()) return;
    Frame& f = stack_.back();
    if (!f.map) {
      ++f.index;
      return;
    }
    if (!f.expect_key) {
      f.expect_key = true;
      return;
    }
    f.expect_key = false;
    f.key = text;
    if (!plain_key) return;  // an alias as a key: reported by the scenario's checks
    const auto [it, inserted] = f.first_line.emplace(text, mark.line + 1);
    if (!inserted) {
      throw ScenarioError(Where(source_, mark) + Path(text) + ": duplicate key, first at line " +
                          std::to_string(it->second));
    }
  }

  void Open(bool map) {
    if (!stack_.empty() && stack_.back().map && stack_.back().expect_key) {
      stack_.back().key = "?";  // a list or mapping as a key
    }
    Frame frame;
    frame.map = map;
    stack_.push_back(std::move(frame));
  }

  void Close() {
    stack_.pop_back();
    if (stack_.empty()) return;
    Frame& f = stack_.back();
    if (!f.map) {
      ++f.index;
    } else {
      f.expect_key = !f.expect_key;
    }
  }

  const std::string& source_;
  std::vector<Frame> stack_;
};

/// A YAML mapping whose keys are consumed one by one; whatever is left
/// over at the end is an unknown key and an error.
class Fields {
 public:
  Fields(const YAML::Node& node, std::string path, const std::string& source)
      : node_(node), path_(std::move(path)), source_(source) {
    if (!node_.IsMap()) Fail(node_, path_.empty() ? "(top level)" : path_, "expected a mapping");
  }

  [[noreturn]] void Fail(const YAML::Node& at, const std::string& key,
                         const std::string& problem) const {
    throw ScenarioError(Where(source_, at.Mark()) + key + ": " + problem);
  }

  std::string Key(const std::string& name) const {
    return path_.empty() ? name : path_ + "." + name;
  }

  bool Has(const std::string& name) const { return static_cast<bool>(node_[name]); }

  YAML::Node Take(const std::string& name) {
    used_.insert(name);
    return node_[name];
  }

  double Double(const std::string& name, double fallback, double min, double max,
                bool min_open = false) {
    const YAML::Node v = Take(name);
    if (!v) return fallback;
    return CheckDouble(v, Key(name), min, max, min_open);
  }

  double CheckDouble(const YAML::Node& v, const std::string& key, double min, double max,
                     bool min_open = false) const {
    double x = 0.0;
    if (!v.IsScalar() || !YAML::convert<double>::decode(v, x)) Fail(v, key, "expected a number");
    if (!std::isfinite(x)) Fail(v, key, "must be finite, got " + v.Scalar());
    if (x < min || x > max || (min_open && x == min)) {
      std::ostringstream range;
      range << "out of range: " << v.Scalar() << " (allowed " << (min_open ? "(" : "[") << min
            << ", " << max << "])";
      Fail(v, key, range.str());
    }
    return x;
  }

  int Int(const std::string& name, int fallback, int min, int max) {
    const YAML::Node v = Take(name);
    if (!v) return fallback;
    return CheckInt(v, Key(name), min, max);
  }

  int CheckInt(const YAML::Node& v, const std::string& key, int min, int max) const {
    long long x = 0;
    if (!v.IsScalar() || !YAML::convert<long long>::decode(v, x)) {
      Fail(v, key, "expected an integer");
    }
    if (x < min || x > max) {
      Fail(v, key,
           "out of range: " + v.Scalar() + " (allowed [" + std::to_string(min) + ", " +
               std::to_string(max) + "])");
    }
    return static_cast<int>(x);
  }

  bool Bool(const std::string& name, bool fallback) {
    const YAML::Node v = Take(name);
    if (!v) return fallback;
    bool x = false;
    if (!v.IsScalar() || !YAML::convert<bool>::decode(v, x))
      Fail(v, Key(name), "expected true or false");
    return x;
  }

  std::string String(const std::string& name, const std::string& fallback) {
    const YAML::Node v = Take(name);
    if (!v) return fallback;
    if (!v.IsScalar()) Fail(v, Key(name), "expected a string");
    return v.Scalar();
  }

  template <typename Enum>
  Enum Choice(const std::string& name, Enum fallback,
              std::initializer_list<std::pair<const char*, Enum>> choices) {
    const YAML::Node v = Take(name);
    if (!v) return fallback;
    std::string allowed;
    for (const auto& [text, value] : choices) {
      if (v.IsScalar() && v.Scalar() == text) return value;
      allowed += allowed.empty() ? text : std::string(", ") + text;
    }
    Fail(v, Key(name), "expected one of " + allowed + (v.IsScalar() ? ", got " + v.Scalar() : ""));
  }

  Vec2 Vector(const std::string& name, const Vec2& fallback, double bound = 1e6) {
    const YAML::Node v = Take(name);
    if (!v) return fallback;
    return CheckVector(v, Key(name), bound);
  }

  Vec2 CheckVector(const YAML::Node& v, const std::string& key, double bound = 1e6) const {
    if (!v.IsSequence() || v.size() != 2) Fail(v, key, "expected [x, y]");
    return Vec2(CheckDouble(v[0], key + "[0]", -bound, bound),
                CheckDouble(v[1], key + "[1]", -bound, bound));
  }

  YAML::Node Sequence(const std::string& name) {
    const YAML::Node v = Take(name);
    if (v && !v.IsSequence()) Fail(v, Key(name), "expected a list");
    return v;
  }

  Fields Sub(const std::string& name) {
    const YAML::Node v = Take(name);
    return Fields(v ? v : YAML::Node(YAML::NodeType::Map), Key(name), source_);
  }

  /// Rejects every key that was not consumed.
  void Finish() const {
    for (const auto& kv : node_) {
      // A key must be a plain name; a list or mapping as a key ({a: b}: 1)
      // is reported like any other unknown key, with its position.
      if (!kv.first.IsScalar()) Fail(kv.first, Key("?"), "a key must be a plain name");
      const std::string name = kv.first.Scalar();
      if (!used_.count(name)) Fail(kv.first, Key(name), "unknown key");
    }
  }

  const YAML::Node& node() const { return node_; }
  const std::string& source() const { return source_; }

 private:
  YAML::Node node_;
  std::string path_;
  const std::string& source_;
  std::set<std::string> used_;
};

constexpr double kBig = 1e6;

void ParseAgent(Fields f, AgentParams& a) {
  a.mass_kg = f.Double("mass_kg", a.mass_kg, 0.0, kBig, true);
  a.damping_Nspm = f.Double("damping_Nspm", a.damping_Nspm, 0.0, kBig);
  a.extra_damping_Nspm = f.Double("extra_damping_Nspm", a.extra_damping_Nspm, 0.0, kBig);
  a.charge_C = f.Double("charge_C", a.charge_C, 0.0, kBig, true);
  a.max_speed_mps = f.Double("max_speed_mps", a.max_speed_mps, 0.0, kBig);
  f.Finish();
}

double Gain(Fields& f, const std::string& name, double scaled) {
  const YAML::Node v = f.node()[name];
  if (v && v.IsScalar() && v.Scalar() == "auto") {
    f.Take(name);
    return scaled;
  }
  return f.Double(name, scaled, 0.0, kBig);
}

void ParseFormation(Fields f, FormationParams& p, RepulsionEvaluation& repulsion,
                    CentreEscapeParams& escape) {
  p.alpha_m = f.Double("alpha_m", p.alpha_m, 0.0, kBig, true);
  // Default "auto": the paper's scaling with alpha (docs/model.md#gains-scaling-with-alpha).
  p.k_sk = Gain(f, "k_sk", ScaledAttractionGain(p.alpha_m));
  p.k_r = Gain(f, "k_r", ScaledRepulsionGain(p.alpha_m));
  if (p.k_sk <= 0.0) f.Fail(f.node()["k_sk"], f.Key("k_sk"), "must be > 0");
  // Approximation of the peer sum for large teams; 0 (default) = exact.
  repulsion.far_field_m = f.Double("far_field_m", repulsion.far_field_m, 0.0, kBig);
  // Remedy for the centre-trapped end state, not the paper; 0 (default) = off
  // (docs/model.md#remedy-centre-escape).
  escape.gain = f.Double("centre_escape_gain", escape.gain, 0.0, 100.0);
  escape.radius_fraction = f.Double("centre_escape_radius", escape.radius_fraction, 0.0, 1.0, true);
  f.Finish();
}

void ParseAvoidance(Fields f, AvoidanceParams& a) {
  a.k_oa = f.Double("k_oa", a.k_oa, 0.0, kBig);
  a.tau_per_m = f.Double("tau_per_m", a.tau_per_m, 0.0, kBig);
  a.k_p = f.Double("k_p", a.k_p, 0.0, kBig);
  a.min_distance_m = f.Double("min_distance_m", a.min_distance_m, 0.0, kBig, true);
  a.entry_force = f.Choice<EntryForce>(
      "entry_force", a.entry_force,
      {{"formation", EntryForce::kFormation}, {"damping", EntryForce::kDamping}});
  f.Finish();
}

void ParseLaw(Fields f, CentreLaw& law) {
  law.kind = f.Choice<CentreLawKind>("kind", CentreLawKind::kNone,
                                     {{"none", CentreLawKind::kNone},
                                      {"constant", CentreLawKind::kConstant},
                                      {"sinusoidal", CentreLawKind::kSinusoidal},
                                      {"waypoints", CentreLawKind::kWaypoints}});
  law.force_N = f.Vector("force_N", law.force_N);
  law.amplitude_N = f.Double("amplitude_N", law.amplitude_N, -kBig, kBig);
  law.length_m = f.Double("length_m", law.length_m, 0.0, kBig, true);
  law.waypoint_gain_Npm = f.Double("gain_Npm", law.waypoint_gain_Npm, 0.0, kBig, true);
  law.max_force_N = f.Double("max_force_N", law.max_force_N, 0.0, kBig, true);
  law.waypoint_tolerance_m = f.Double("tolerance_m", law.waypoint_tolerance_m, 0.0, kBig, true);
  if (const YAML::Node wps = f.Sequence("waypoints_m")) {
    for (size_t i = 0; i < wps.size(); ++i) {
      law.waypoints_m.push_back(
          f.CheckVector(wps[i], f.Key("waypoints_m") + "[" + std::to_string(i) + "]"));
    }
    if (law.waypoints_m.size() > 256) f.Fail(wps, f.Key("waypoints_m"), "at most 256 waypoints");
  }
  if (law.kind == CentreLawKind::kWaypoints && law.waypoints_m.empty()) {
    f.Fail(f.node(), f.Key("waypoints_m"), "the waypoints law needs at least one waypoint");
  }
  f.Finish();
}

void ParseCentre(Fields f, Scenario& s) {
  s.centre_initial.p_m = f.Vector("position_m", s.centre_initial.p_m);
  s.centre_initial.v_mps = f.Vector("velocity_mps", s.centre_initial.v_mps);
  ParseLaw(f.Sub("law"), s.navigation.centre_law);
  f.Finish();
}

void ParseObstacles(Fields& top, Scenario& s) {
  const YAML::Node list = top.Sequence("obstacles");
  if (!list) return;
  if (list.size() > static_cast<size_t>(kMaxObstacles)) {
    top.Fail(list, "obstacles", "at most " + std::to_string(kMaxObstacles) + " obstacles");
  }
  std::set<int> ids;
  for (size_t i = 0; i < list.size(); ++i) {
    Fields f(list[i], "obstacles[" + std::to_string(i) + "]", top.source());
    Obstacle o;
    o.id = f.Int("id", static_cast<int>(i), 0, 1 << 30);
    if (!ids.insert(o.id).second)
      f.Fail(f.node()["id"], f.Key("id"), "duplicate obstacle id " + std::to_string(o.id));
    o.shape = f.Choice<ObstacleShape>(
        "shape", ObstacleShape::kRectangle,
        {{"rectangle", ObstacleShape::kRectangle}, {"circle", ObstacleShape::kCircle}});
    if (!f.Has("centre_m")) f.Fail(f.node(), f.Key("centre_m"), "missing (the obstacle's centre)");
    o.centre_m = f.Vector("centre_m", o.centre_m);
    if (o.shape == ObstacleShape::kRectangle) {
      o.half_extent_m = f.Vector("half_extent_m", o.half_extent_m);
      if (o.half_extent_m.minCoeff() <= 0.0) {
        f.Fail(f.node()["half_extent_m"], f.Key("half_extent_m"), "half sides must be > 0");
      }
    } else {
      o.radius_m = f.Double("radius_m", o.radius_m, 0.0, kBig, true);
    }
    o.influence_m = f.Double("influence_m", o.influence_m, 0.0, kBig, true);
    f.Finish();
    s.navigation.obstacles.push_back(o);
  }
}

void ParseRobots(Fields& top, Scenario& s) {
  const YAML::Node list = top.Sequence("robots");
  if (!list || list.size() == 0) top.Fail(top.node(), "robots", "missing: a scenario needs robots");
  if (list.size() > static_cast<size_t>(kMaxRobots)) {
    top.Fail(list, "robots", "at most " + std::to_string(kMaxRobots) + " robots");
  }
  std::set<int> ids;
  std::vector<RobotSpec> in_file_order;
  for (size_t i = 0; i < list.size(); ++i) {
    Fields f(list[i], "robots[" + std::to_string(i) + "]", top.source());
    RobotSpec r;
    r.id = f.Int("id", static_cast<int>(i) + 1, 0, kMaxRobotId);
    if (!ids.insert(r.id).second)
      f.Fail(f.node()["id"] ? f.node()["id"] : f.node(), f.Key("id"),
             "duplicate robot id " + std::to_string(r.id));
    if (!f.Has("position_m")) f.Fail(f.node(), f.Key("position_m"), "missing (initial position)");
    r.position_m = f.Vector("position_m", r.position_m);
    r.heading_rad = f.Double("heading_rad", r.heading_rad, -10.0, 10.0);
    // Singular starts (docs/scenarios.md, "Singular starts"): the
    // avoidance field of Eq. 5 grows as 1/r^3 towards an obstacle's boundary
    // and is clamped at avoidance.min_distance_m, its normal is undefined at
    // a circle's centre; the repulsion of Eq. 3 is singular where two agents
    // coincide.
    const double min_clearance_m = s.navigation.avoidance.min_distance_m;
    for (const Obstacle& o : s.navigation.obstacles) {
      const double d = DistanceToBoundary(o, r.position_m).distance_m;
      if (d < 0.0) {
        f.Fail(f.node()["position_m"], f.Key("position_m"),
               "robot " + std::to_string(r.id) + " starts inside obstacle " + std::to_string(o.id));
      }
      if (d < min_clearance_m) {
        std::ostringstream problem;
        problem << "robot " << r.id << " starts " << d << " m from the boundary of obstacle "
                << o.id << " (at least avoidance.min_distance_m = " << min_clearance_m
                << " m: the avoidance field is singular on the boundary)";
        f.Fail(f.node()["position_m"], f.Key("position_m"), problem.str());
      }
    }
    for (size_t j = 0; j < in_file_order.size(); ++j) {
      const double d = (r.position_m - in_file_order[j].position_m).norm();
      if (d < kMinStartSeparation_m) {
        std::ostringstream problem;
        problem << "robot " << r.id << " starts " << d << " m from robot " << in_file_order[j].id
                << " (robots[" << j << "]; at least " << kMinStartSeparation_m
                << " m apart: the repulsion between two agents is singular where they coincide)";
        f.Fail(f.node()["position_m"], f.Key("position_m"), problem.str());
      }
    }
    f.Finish();
    in_file_order.push_back(r);
    s.robots.push_back(r);
  }
  const size_t min_robots = s.kind == ScenarioKind::kTracking ? 1 : 2;
  if (s.robots.size() < min_robots) {
    top.Fail(list, "robots",
             "too few robots: " + std::to_string(s.robots.size()) + " (a " + KindName(s.kind) +
                 " scenario needs at least " + std::to_string(min_robots) + ")");
  }
  std::sort(s.robots.begin(), s.robots.end(),
            [](const RobotSpec& a, const RobotSpec& b) { return a.id < b.id; });
}

void ParseFaults(Fields& top, Scenario& s) {
  const YAML::Node list = top.Sequence("faults");
  if (!list) return;
  for (size_t i = 0; i < list.size(); ++i) {
    Fields f(list[i], "faults[" + std::to_string(i) + "]", top.source());
    FaultSpec fault;
    if (!f.Has("robot_id")) f.Fail(f.node(), f.Key("robot_id"), "missing");
    fault.robot_id = f.Int("robot_id", 0, 0, kMaxRobotId);
    const bool known = std::any_of(s.robots.begin(), s.robots.end(),
                                   [&](const RobotSpec& r) { return r.id == fault.robot_id; });
    if (!known)
      f.Fail(f.node()["robot_id"], f.Key("robot_id"),
             "no robot with id " + std::to_string(fault.robot_id));
    fault.time_s = f.Double("time_s", 0.0, 0.0, s.duration_s);
    fault.kind = f.Choice<FaultKind>("kind", FaultKind::kLeave, {{"leave", FaultKind::kLeave}});
    f.Finish();
    s.faults.push_back(fault);
  }
}

void ParseActuator(Fields f, ActuatorParams& a) {
  a.kind = f.Choice<ActuatorKind>("kind", a.kind,
                                  {{"unlimited", ActuatorKind::kUnlimited},
                                   {"torque_limit", ActuatorKind::kTorqueLimit},
                                   {"dc_motor", ActuatorKind::kDcMotor}});
  a.max_torque_Nm = f.Double("max_torque_Nm", a.max_torque_Nm, 0.0, kBig, true);
  a.stall_torque_Nm = f.Double("stall_torque_Nm", a.stall_torque_Nm, 0.0, kBig, true);
  a.no_load_speed_radps = f.Double("no_load_speed_radps", a.no_load_speed_radps, 0.0, kBig, true);
  f.Finish();
}

/// The physical keys of a robot (robot and robot.plant), over the values in `r`.
void ParseRobotBody(Fields& f, RobotParams& r) {
  r.mass_kg = f.Double("mass_kg", r.mass_kg, 0.0, kBig, true);
  r.inertia_kgm2 = f.Double("inertia_kgm2", r.inertia_kgm2, 0.0, kBig, true);
  r.wheel_radius_m = f.Double("wheel_radius_m", r.wheel_radius_m, 0.0, kBig, true);
  r.half_axle_m = f.Double("half_axle_m", r.half_axle_m, 0.0, kBig, true);
  r.max_speed_mps = f.Double("max_speed_mps", r.max_speed_mps, 0.0, kBig, true);
  r.max_turn_rate_radps = f.Double("max_turn_rate_radps", r.max_turn_rate_radps, 0.0, kBig, true);
  ParseActuator(f.Sub("actuator"), r.actuator);
}

void ParseRobotParams(Fields f, Scenario& s) {
  // robot.preset first: the other keys override single values of it.
  if (f.Has("preset")) {
    const YAML::Node v = f.node()["preset"];
    const std::string name = f.String("preset", "");
    const std::optional<RobotPreset> preset = FindRobotPreset(name);
    if (!preset) {
      f.Fail(v, f.Key("preset"),
             "unknown robot preset " + name + " (expected one of " + RobotPresetNames() + ")");
    }
    s.robot = preset->robot;
    s.contacts.footprint_radius_m = preset->footprint_radius_m;
  }
  ParseRobotBody(f, s.robot);
  s.robot_substeps = f.Int("substeps", s.robot_substeps, 1, 1000);
  // The body: a disc of this radius (default: the preset's, else the plant's half axle).
  s.contacts.footprint_radius_m =
      f.Double("footprint_radius_m", s.contacts.footprint_radius_m, 0.0, kBig, true);
  // robot.plant: the world's robots where they differ from the on-board model.
  if (f.Has("plant")) {
    Fields plant = f.Sub("plant");
    RobotParams p = s.robot;
    ParseRobotBody(plant, p);
    plant.Finish();
    s.plant = p;
  }
  f.Finish();
}

/// The top-level `contacts` key: what a contact between bodies does.
void ParseContacts(Fields& top, Scenario& s) {
  if (top.Has("contacts") && s.kind == ScenarioKind::kNavigation) {
    top.Fail(top.node()["contacts"], "contacts",
             "navigation runs have no robot bodies (point-mass agents); contacts are measured in "
             "tracking and integrated runs");
  }
  s.contacts.policy = top.Choice<ContactPolicy>(
      "contacts", s.contacts.policy,
      {{"record", ContactPolicy::kRecord}, {"fail", ContactPolicy::kFail}});
}

/// The `safety` section: the barrier-certificate layer on the navigation
/// agents (docs/safety.md). Needs the robots, their footprint and the law.
void ParseSafety(Fields f, Scenario& s) {
  SafetyParams& c = s.navigation.safety;
  c.barrier = f.Bool("barrier", c.barrier);
  c.gamma_per_s = f.Double("gamma_per_s", c.gamma_per_s, 0.0, 1e3, true);
  c.margin_m = f.Double("margin_m", c.margin_m, 0.0, 1e3);
  c.radius_m = s.FootprintRadius();
  if (c.barrier && s.kind != ScenarioKind::kIntegrated) {
    f.Fail(f.node()["barrier"], f.Key("barrier"),
           "acts on the navigation agents of integrated runs (kind: integrated)");
  }
  if (c.barrier && s.navigation_law.name != kPaperLawName) {
    f.Fail(f.node()["barrier"], f.Key("barrier"),
           "needs navigation.law paper (another law steps its own agent)");
  }
  if (c.barrier && s.robots.size() > static_cast<size_t>(kMaxSafetyTeam)) {
    f.Fail(f.node()["barrier"], f.Key("barrier"),
           "supports teams of up to " + std::to_string(kMaxSafetyTeam) + " robots");
  }
  f.Finish();
}

void ParseDisturbance(Fields f, DisturbanceParams& d) {
  d.kind = f.Choice<DisturbanceKind>("kind", d.kind,
                                     {{"none", DisturbanceKind::kNone},
                                      {"constant", DisturbanceKind::kConstant},
                                      {"sinusoidal", DisturbanceKind::kSinusoidal},
                                      {"random", DisturbanceKind::kRandom}});
  d.amplitude_Nm = f.Vector("amplitude_Nm", d.amplitude_Nm);
  d.frequency_hz = f.Double("frequency_hz", d.frequency_hz, 0.0, kBig, true);
  d.seed = static_cast<std::uint64_t>(f.Int("seed", 0, 0, 1 << 30));
  f.Finish();
}

/// The sliding-mode keys of `tracking` are refused with another controller
/// (they would be ignored); its own keys go under tracking.params.
void RefuseSlidingModeKeys(const Fields& f, const std::string& controller) {
  for (const auto& kv : f.node()) {
    if (!kv.first.IsScalar()) continue;
    const std::string name = kv.first.Scalar();
    if (name == "controller" || name == "params") continue;
    f.Fail(kv.first, f.Key(name),
           "a gain of the sliding_mode controller, but tracking.controller is " + controller +
               " (its parameters go under tracking.params)");
  }
}

void ParseTracking(Fields f, TrackingParams& t, double sample_time_s) {
  t.k0 = f.Double("k0", t.k0, 0.0, kBig, true);
  t.k1_per_s = f.Double("k1_per_s", t.k1_per_s, 0.0, kBig, true);
  t.k2_per_s = f.Double("k2_per_s", t.k2_per_s, 0.0, kBig, true);
  t.k3_position_per_s = f.Double("k3_position_per_s", t.k3_position_per_s, 0.0, kBig, true);
  t.k3_heading_per_s = f.Double("k3_heading_per_s", t.k3_heading_per_s, 0.0, kBig, true);
  t.p_diag = f.Vector("p_diag", t.p_diag);
  t.q_diag = f.Vector("q_diag", t.q_diag);
  if (t.p_diag.minCoeff() <= 0.0)
    f.Fail(f.node()["p_diag"], f.Key("p_diag"), "P must be positive definite");
  if (t.q_diag.minCoeff() <= 0.0)
    f.Fail(f.node()["q_diag"], f.Key("q_diag"), "Q must be positive definite");
  t.rho_deadband_m = f.Double("rho_deadband_m", t.rho_deadband_m, 0.0, kBig, true);
  t.phi_deadband_rad = f.Double("phi_deadband_rad", t.phi_deadband_rad, 0.0, 3.2, true);
  t.origin_m = f.Vector("origin_m", t.origin_m);
  t.min_rho_m = f.Double("min_rho_m", t.min_rho_m, 0.0, kBig, true);
  t.limit_k0 = f.Bool("limit_k0", t.limit_k0);
  t.min_coupling = f.Double("min_coupling", t.min_coupling, 0.0, 1.0, true);
  t.heading_mode_stops = f.Bool("heading_mode_stops", t.heading_mode_stops);
  t.latch_direction_when_stationary =
      f.Bool("latch_direction_when_stationary", t.latch_direction_when_stationary);
  t.direction_hysteresis = f.Double("direction_hysteresis", t.direction_hysteresis, 0.0, 1.0);
  t.direction_from_travel = f.Bool("direction_from_travel", t.direction_from_travel);
  t.min_travel_speed_mps = f.Double("min_travel_speed_mps", t.min_travel_speed_mps, 0.0, kBig);
  t.boundary_layer = f.Vector("boundary_layer", t.boundary_layer);
  if (t.boundary_layer.minCoeff() < 0.0)
    f.Fail(f.node()["boundary_layer"], f.Key("boundary_layer"), "widths must be >= 0");
  const double dwell_s = f.Double("mode_dwell_s", 0.0, 0.0, 1e4);
  t.mode_dwell_samples =
      static_cast<int>(std::min<long long>(std::llround(dwell_s / sample_time_s), 1000000000));
  f.Finish();
}

/// One value of a law parameter, checked against its spec.
ParamValue ParseParamValue(const Fields& f, const YAML::Node& v, const std::string& key,
                           const ParamSpec& spec) {
  ParamValue value;
  switch (spec.type) {
    case ParamType::kNumber:
      value.number = f.CheckDouble(v, key, spec.min, spec.max, spec.min_open);
      break;
    case ParamType::kInteger: {
      const double lo = std::max(spec.min, -1e15), hi = std::min(spec.max, 1e15);
      long long x = 0;
      if (!v.IsScalar() || !YAML::convert<long long>::decode(v, x)) {
        f.Fail(v, key, "expected an integer");
      }
      if (x < lo || x > hi || (spec.min_open && x == spec.min)) {
        std::ostringstream range;
        range << "out of range: " << v.Scalar() << " (allowed " << (spec.min_open ? "(" : "[") << lo
              << ", " << hi << "])";
        f.Fail(v, key, range.str());
      }
      value.number = static_cast<double>(x);
      break;
    }
    case ParamType::kBool:
      if (!v.IsScalar() || !YAML::convert<bool>::decode(v, value.flag)) {
        f.Fail(v, key, "expected true or false");
      }
      break;
    case ParamType::kChoice: {
      std::string allowed;
      for (const std::string& c : spec.choices) {
        if (v.IsScalar() && v.Scalar() == c) value.text = c;
        if (!allowed.empty()) allowed += ", ";
        allowed += c;
      }
      if (value.text.empty()) {
        f.Fail(v, key, "expected one of " + allowed + (v.IsScalar() ? ", got " + v.Scalar() : ""));
      }
      break;
    }
    case ParamType::kVector: {
      if (!v.IsSequence() || v.size() != 2) f.Fail(v, key, "expected [x, y]");
      value.vectors.emplace_back(f.CheckDouble(v[0], key + "[0]", spec.min, spec.max),
                                 f.CheckDouble(v[1], key + "[1]", spec.min, spec.max));
      break;
    }
    case ParamType::kVectorList: {
      if (!v.IsSequence()) f.Fail(v, key, "expected a list of [x, y]");
      if (v.size() > spec.max_items) {
        f.Fail(v, key, "at most " + std::to_string(spec.max_items) + " entries");
      }
      for (size_t i = 0; i < v.size(); ++i) {
        const std::string item = key + "[" + std::to_string(i) + "]";
        if (!v[i].IsSequence() || v[i].size() != 2) f.Fail(v[i], item, "expected [x, y]");
        value.vectors.emplace_back(f.CheckDouble(v[i][0], item + "[0]", spec.min, spec.max),
                                   f.CheckDouble(v[i][1], item + "[1]", spec.min, spec.max));
      }
      break;
    }
  }
  return value;
}

/// A law's `params` mapping against its schema: every declared parameter
/// given or defaulted, a required one missing, an unknown one refused.
/// `anchor` positions a missing key when the mapping itself is absent.
LawParams ParseLawParams(Fields f, const ParamSchema& schema, const YAML::Node& anchor,
                         const std::string& law_what) {
  LawParams params;
  std::string known;
  for (const ParamSpec& spec : schema) {
    if (!known.empty()) known += ", ";
    known += spec.name;
  }
  for (const auto& kv : f.node()) {
    if (!kv.first.IsScalar()) f.Fail(kv.first, f.Key("?"), "a key must be a plain name");
    const std::string name = kv.first.Scalar();
    const bool declared = std::any_of(schema.begin(), schema.end(),
                                      [&](const ParamSpec& p) { return p.name == name; });
    if (!declared) {
      f.Fail(
          kv.first, f.Key(name),
          "unknown key (" + law_what + " takes " + (known.empty() ? "no parameters" : known) + ")");
    }
  }
  for (const ParamSpec& spec : schema) {
    const YAML::Node v = f.Take(spec.name);
    if (!v) {
      if (spec.required) {
        const YAML::Node& at = f.node().Mark().line >= 0 ? f.node() : anchor;
        f.Fail(at, f.Key(spec.name),
               "missing: " + law_what + " requires it (" + ParamTypeName(spec.type) +
                   (spec.unit.empty() ? "" : " [" + spec.unit + "]") + ": " + spec.doc + ")");
      }
      params.Set(spec.name, spec.type, spec.fallback, false);
      continue;
    }
    params.Set(spec.name, spec.type, ParseParamValue(f, v, f.Key(spec.name), spec), true);
  }
  f.Finish();
  return params;
}

/// The law's own check of its params against the roster, reported at the
/// parameter's key.
template <typename Type>
void CheckLawParams(const Fields& params_fields, const YAML::Node& anchor, const Type& type,
                    const LawParams& params, const std::vector<RobotSpec>& robots) {
  if (!type.check) return;
  std::vector<int> roster;
  for (const RobotSpec& r : robots) roster.push_back(r.id);
  try {
    type.check(params, roster);
  } catch (const LawParamError& e) {
    const YAML::Node v = params_fields.node()[e.key()];
    params_fields.Fail(
        v ? v : (params_fields.node().Mark().line >= 0 ? params_fields.node() : anchor),
        params_fields.Key(e.key()), e.what());
  }
}

std::string BaseDir(const std::string& source) {
  return std::filesystem::path(source).parent_path().string();
}

/// `navigation: {law: NAME, params: {...}}`.
void ParseNavigationLaw(Fields f, const YAML::Node& root, Scenario& s) {
  const YAML::Node law_node = f.Take("law");
  LawChoice& choice = s.navigation_law;
  choice.base_dir = BaseDir(f.source());
  if (law_node) {
    if (!law_node.IsScalar()) f.Fail(law_node, f.Key("law"), "expected a law name");
    choice.name = law_node.Scalar();
  }
  std::shared_ptr<const NavigationLawType> type;
  try {
    type = ResolveNavigationLaw(choice.name, choice.base_dir);
  } catch (const std::exception& e) {
    f.Fail(law_node, f.Key("law"), e.what());
  }
  const YAML::Node anchor = law_node ? law_node : root;
  Fields params = f.Sub("params");
  choice.params = ParseLawParams(params, type->schema, anchor, "navigation law " + choice.name);
  CheckLawParams(params, anchor, *type, choice.params, s.robots);
  f.Finish();
  if (choice.name != kPaperLawName && s.kind == ScenarioKind::kTracking) {
    f.Fail(law_node, f.Key("law"), "a tracking scenario runs no navigation layer");
  }
  if (choice.name != kPaperLawName) {
    // The paper law's own sections would be ignored by another law.
    for (const char* section : {"formation", "avoidance"}) {
      if (root[section]) {
        throw ScenarioError(Where(f.source(), root[section].Mark()) + section +
                            ": a section of navigation law paper, but navigation.law is " +
                            choice.name + " (its parameters go under navigation.params)");
      }
    }
  }
}

/// `tracking: {controller: NAME, params: {...}}` (the rest of `tracking`
/// is the sliding mode's gains, ParseTracking).
void ParseTrackingController(const YAML::Node& tracking, const YAML::Node& root,
                             const std::string& source, Scenario& s) {
  LawChoice& choice = s.tracking_controller;
  choice.base_dir = BaseDir(source);
  if (!tracking || !tracking.IsMap()) return;  // ParseTracking reports a non-mapping
  const YAML::Node name_node = tracking["controller"];
  if (name_node) {
    if (!name_node.IsScalar()) {
      throw ScenarioError(Where(source, name_node.Mark()) +
                          "tracking.controller: expected a controller name");
    }
    choice.name = name_node.Scalar();
  }
  std::shared_ptr<const TrackingControllerType> type;
  try {
    type = ResolveTrackingController(choice.name, choice.base_dir);
  } catch (const std::exception& e) {
    throw ScenarioError(Where(source, name_node.Mark()) + "tracking.controller: " + e.what());
  }
  const YAML::Node anchor = name_node ? name_node : root;
  const YAML::Node params_node = tracking["params"];
  Fields params(params_node ? params_node : YAML::Node(YAML::NodeType::Map), "tracking.params",
                source);
  choice.params =
      ParseLawParams(params, type->schema, anchor, "tracking controller " + choice.name);
  CheckLawParams(params, anchor, *type, choice.params, s.robots);
  if (choice.name != kSlidingModeName && s.kind == ScenarioKind::kNavigation) {
    throw ScenarioError(Where(source, name_node.Mark()) +
                        "tracking.controller: a navigation scenario runs no tracking controller");
  }
  if (choice.name != kSlidingModeName) {
    RefuseSlidingModeKeys(Fields(tracking, "tracking", source), choice.name);
    const YAML::Node governor =
        root["schedule"] ? root["schedule"]["governor_torque_fraction"] : YAML::Node();
    if (s.schedule.governor_torque_fraction > 0.0) {
      throw ScenarioError(Where(source, governor.Mark()) +
                          "schedule.governor_torque_fraction: the governed reference runs the "
                          "sliding_mode controller on its virtual robot; not with "
                          "tracking.controller " +
                          choice.name);
    }
  }
}

void ParseSchedule(Fields f, Scenario& s) {
  IntegratedSchedule& c = s.schedule;
  const double dt = s.navigation.sample_time_s;
  c.hold_s = f.Double("hold_s", c.hold_s, 0.0, 1e5);
  c.batch_s = f.Double("batch_s", c.batch_s, dt, 1e5);
  c.generation_s = f.Double("generation_s", c.generation_s, dt, c.batch_s);
  c.waypoint_period_s = f.Double("waypoint_period_s", c.waypoint_period_s, dt, c.generation_s);
  c.join = f.Choice<BatchJoin>(
      "join", c.join, {{"paper", BatchJoin::kPaper}, {"continuous", BatchJoin::kContinuous}});
  if (c.join == BatchJoin::kContinuous && c.batch_s < 2.0 * c.generation_s) {
    f.Fail(f.node()["join"], f.Key("join"),
           "continuous needs batch_s >= 2 generation_s (the stretched reference may only use "
           "waypoints already generated)");
  }
  c.curve = f.Choice<ReferenceCurve>(
      "curve", c.curve, {{"cubic", ReferenceCurve::kCubic}, {"quintic", ReferenceCurve::kQuintic}});
  if (c.curve != ReferenceCurve::kCubic && c.join != BatchJoin::kContinuous) {
    f.Fail(f.node()["curve"], f.Key("curve"), "needs join: continuous");
  }
  c.governor_torque_fraction =
      f.Double("governor_torque_fraction", c.governor_torque_fraction, 0.0, 1.0);
  if (c.governor_torque_fraction > 0.0 && c.join != BatchJoin::kContinuous) {
    f.Fail(f.node()["governor_torque_fraction"], f.Key("governor_torque_fraction"),
           "needs join: continuous");
  }
  const ScheduleSteps st = ToSteps(c, dt);
  // Only present keys are range-checked above, so a default can still be
  // shorter than a sample (waypoint_period_s = 0.1 s with sample_time_s =
  // 0.5 s): every period must be at least one sample, whatever the kind.
  const std::pair<const char*, long long> periods[] = {
      {"batch_s", st.batch}, {"generation_s", st.generation}, {"waypoint_period_s", st.waypoint}};
  for (const auto& [name, steps] : periods) {
    if (steps < 1) {
      std::ostringstream problem;
      problem << "shorter than one sample (sample_time_s = " << dt
              << " s); set it to a multiple of sample_time_s";
      f.Fail(f.Has(name) ? f.node()[name] : f.node(), f.Key(name), problem.str());
    }
  }
  if (st.generation / st.waypoint > kMaxWaypointsPerBatch) {
    f.Fail(f.node(), f.Key("waypoint_period_s"),
           "more than " + std::to_string(kMaxWaypointsPerBatch) + " waypoints per batch");
  }
  if (st.generation % st.waypoint != 0) {
    f.Fail(f.node(), f.Key("generation_s"), "must be a whole number of waypoint periods");
  }
  f.Finish();
}

void ParseReference(Fields f, UnicycleReferenceSpec& r) {
  const Vec2 p = f.Vector("position_m", Vec2(r.start.x_m, r.start.y_m));
  r.start.x_m = p.x();
  r.start.y_m = p.y();
  r.start.theta_rad = f.Double("heading_rad", r.start.theta_rad, -10.0, 10.0);
  r.v_mps = f.Double("v_mps", r.v_mps, -kBig, kBig);
  r.omega_radps = f.Double("omega_radps", r.omega_radps, -kBig, kBig);
  r.stop_time_s = f.Double("stop_time_s", r.stop_time_s, 0.0, 1e9);
  f.Finish();
}

void ParseRadio(Fields f, RadioParams& r) {
  r.enabled = true;  // the section's presence turns the channel on
  const YAML::Node range = f.node()["range_m"];
  double x = 0.0;
  if (range && range.IsScalar() &&
      (range.Scalar() == "inf" ||
       (YAML::convert<double>::decode(range, x) && std::isinf(x) && x > 0.0))) {
    f.Take("range_m");  // unlimited, the default
  } else {
    r.range_m = f.Double("range_m", r.range_m, 0.0, kBig);
  }
  r.loss_probability = f.Double("loss_probability", r.loss_probability, 0.0, 1.0);
  r.latency_samples = f.Int("latency_samples", r.latency_samples, 0, 10000);
  r.seed = static_cast<std::uint64_t>(f.Int("seed", 0, 0, 2147483647));
  r.peer_timeout_s = f.Double("peer_timeout_s", r.peer_timeout_s, 0.0, 1e5, true);
  f.Finish();
}

/// The `network` section: how the robots exchange their states.
void ParseNetwork(Fields f, NetworkSpec& n) {
  n.exchange = f.Choice<ExchangeMode>("exchange", n.exchange,
                                      {{ExchangeName(ExchangeMode::kDirect), ExchangeMode::kDirect},
                                       {ExchangeName(ExchangeMode::kRelay), ExchangeMode::kRelay}});
  if (f.Has("radio")) ParseRadio(f.Sub("radio"), n.radio);
  f.Finish();
}

}  // namespace

const char* ExchangeName(ExchangeMode mode) {
  switch (mode) {
    case ExchangeMode::kDirect:
      return "direct";
    case ExchangeMode::kRelay:
      return "relay";
  }
  return "?";
}

ExchangeMode ExchangeFromName(const std::string& name) {
  for (ExchangeMode m : {ExchangeMode::kDirect, ExchangeMode::kRelay}) {
    if (name == ExchangeName(m)) return m;
  }
  throw ScenarioError("exchange: expected direct or relay, got " + name);
}

void ApplyExchange(Scenario& scenario, const std::string& exchange, bool realtime) {
  if (!exchange.empty()) scenario.network.exchange = ExchangeFromName(exchange);
  if (realtime && scenario.network.exchange == ExchangeMode::kRelay) {
    throw ScenarioError(
        "--realtime with exchange relay: the world relays the states of step k-1 in tick k, a "
        "lockstep exchange; run relay in lockstep (with --pace for wall-clock pacing) or "
        "--realtime with --exchange direct");
  }
  if (scenario.network.radio.enabled && scenario.network.exchange != ExchangeMode::kRelay) {
    throw ScenarioError(
        "network.radio: the nodes apply the simulated radio to the states the world relays; run "
        "it with exchange relay (--exchange relay), or in formation_sim");
  }
}

namespace {

/// A team whose coupling through the exchange, held over a sample, is
/// beyond what the sampled model can bring to rest
/// (docs/model.md#the-held-exchange): refused before anything runs, with the
/// largest sample time that would be accepted.
void CheckHeldExchange(const Fields& top, const YAML::Node& root, const Scenario& s) {
  if (s.kind == ScenarioKind::kTracking) return;  // no navigation layer
  const int n = static_cast<int>(s.robots.size());
  const double number = HeldExchangeNumber(s.navigation, n);
  if (!(number > kMaxHeldExchangeNumber)) return;
  const FormationParams& f = s.navigation.formation;
  const double q = s.navigation.agent.charge_C;
  const double r = EquilibriumRadius(f, q, n);
  const double damping = s.navigation.agent.damping_Nspm + s.navigation.agent.extra_damping_Nspm;
  std::ostringstream problem;
  problem << "too long for this team: the regular " << n << "-gon of r* = " << r
          << " m has neighbours " << 2.0 * r * std::sin(std::numbers::pi / n)
          << " m apart, where Eq. 3 couples each robot to its peers with K_c = "
          << ExchangeCouplingStiffness(f, q, n)
          << " N/m; the peers' positions are held over a sample, and K_c dt / (B + k_d) = "
          << number << " is beyond " << kMaxHeldExchangeNumber
          << " (docs/model.md#the-held-exchange): the team would oscillate or diverge at any "
             "substeps";
  if (damping > 0.0) {
    problem << "; sample_time_s <= "
            << kMaxHeldExchangeNumber * damping / ExchangeCouplingStiffness(f, q, n)
            << " s is accepted";
  }
  const YAML::Node at = root["sample_time_s"] ? root["sample_time_s"] : root["robots"];
  top.Fail(at, "sample_time_s", problem.str());
}

}  // namespace

const char* KindName(ScenarioKind kind) {
  switch (kind) {
    case ScenarioKind::kNavigation:
      return "navigation";
    case ScenarioKind::kTracking:
      return "tracking";
    case ScenarioKind::kIntegrated:
      return "integrated";
  }
  return "?";
}

void CheckYamlStructure(const std::string& yaml_text, const std::string& source) {
  try {
    std::istringstream in(yaml_text);
    YAML::Parser parser(in);
    DuplicateKeyCheck check(source);
    if (!parser.HandleNextDocument(check)) return;
    struct SecondDocument : DuplicateKeyCheck {
      using DuplicateKeyCheck::DuplicateKeyCheck;
      void OnDocumentStart(const YAML::Mark& mark) override { throw mark; }
    } second(source);
    try {
      parser.HandleNextDocument(second);
    } catch (const YAML::Mark& mark) {
      throw ScenarioError(Where(source, mark) +
                          "a second YAML document (a file holds one; the rest would be ignored)");
    }
  } catch (const YAML::Exception& e) {
    throw ScenarioError(Where(source, e.mark) + e.msg);
  }
}

Scenario ParseScenario(const std::string& yaml_text, const std::string& source) {
  RegisterPluginResolver();
  CheckYamlStructure(yaml_text, source);
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(Where(source, e.mark) + e.msg);
  }
  if (!root || root.IsNull()) throw ScenarioError(source + ": empty scenario file");

  Scenario s;
  Fields top(root, "", source);
  s.name = top.String("name", std::filesystem::path(source).stem().string());
  s.description = top.String("description", "");
  s.kind = top.Choice<ScenarioKind>("kind", ScenarioKind::kNavigation,
                                    {{"navigation", ScenarioKind::kNavigation},
                                     {"tracking", ScenarioKind::kTracking},
                                     {"integrated", ScenarioKind::kIntegrated}});
  s.duration_s = top.Double("duration_s", s.duration_s, 0.0, 1e5, true);
  s.navigation.sample_time_s =
      top.Double("sample_time_s", s.navigation.sample_time_s, 0.0, 1.0, true);
  s.navigation.substeps = top.Int("substeps", s.navigation.substeps, 1, 1000);
  if (s.duration_s / s.navigation.sample_time_s > 1e8) {
    top.Fail(root["duration_s"], "duration_s", "more than 1e8 samples");
  }
  ParseAgent(top.Sub("agent"), s.navigation.agent);
  ParseFormation(top.Sub("formation"), s.navigation.formation, s.navigation.repulsion,
                 s.navigation.centre_escape);
  ParseAvoidance(top.Sub("avoidance"), s.navigation.avoidance);
  ParseCentre(top.Sub("centre"), s);
  ParseObstacles(top, s);
  ParseRobots(top, s);
  CheckHeldExchange(top, root, s);
  ParseFaults(top, s);
  ParseRobotParams(top.Sub("robot"), s);
  ParseContacts(top, s);
  ParseDisturbance(top.Sub("disturbance"), s.disturbance);
  {
    // controller and params are the law's; the other keys the sliding mode's.
    Fields tracking = top.Sub("tracking");
    tracking.Take("controller");
    tracking.Take("params");
    ParseTracking(tracking, s.tracking, s.navigation.sample_time_s);
  }
  ParseSchedule(top.Sub("schedule"), s);
  ParseNavigationLaw(top.Sub("navigation"), root, s);
  ParseSafety(top.Sub("safety"), s);
  ParseTrackingController(root["tracking"], root, source, s);
  ParseReference(top.Sub("reference"), s.reference);
  {
    Fields out = top.Sub("output");
    s.output.every_n_steps = out.Int("every_n_steps", s.output.every_n_steps, 1, 1 << 30);
    s.output.plots = out.Bool("plots", s.output.plots);
    out.Finish();
  }
  ParseNetwork(top.Sub("network"), s.network);
  top.Finish();
  return s;
}

Scenario LoadScenario(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(path + ": cannot open scenario file");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseScenario(text.str(), path);
}

}  // namespace formation::io
