#include "codec.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <span>
#include <stdexcept>
#include <type_traits>

#include "codec_fields.hpp"
#include "formation_io/printable.hpp"

namespace formation::spy {

std::span<const char* const> EnumNames(std::string_view field) {
  // Indexed by the field's value (idl/formation.idl).
  static constexpr const char* kMode[] = {"forward", "reverse", "heading"};
  static constexpr const char* kZonePhase[] = {"never_inside", "inside", "left"};
  static constexpr const char* kShape[] = {"rectangle", "circle"};
  static constexpr const char* kLawKind[] = {"none", "constant", "sinusoidal", "waypoints"};
  if (field == "mode") return kMode;
  if (field == "zone_phase") return kZonePhase;
  if (field == "shape") return kShape;
  if (field == "law_kind") return kLawKind;
  return {};
}

namespace {

// ---- writing ----------------------------------------------------------------

template <class V>
Json Value(const V& v) {
  if constexpr (std::is_same_v<V, double>) {
    if (!std::isfinite(v)) return nullptr;
    return v;
  } else if constexpr (std::is_same_v<V, bool>) {
    return v;
  } else if constexpr (std::is_array_v<V>) {  // bounded string: char[N+1]
    // A sample's string is whatever its writer put there: bytes that are not
    // printable UTF-8 are escaped (io::Printable), so JSON output never
    // fails on them (and a recording of such a sample replays the escape).
    return io::Printable(std::string_view(v, strnlen(v, sizeof v)));
  } else if constexpr (std::is_same_v<V, uint8_t> || std::is_same_v<V, uint16_t>) {
    return static_cast<unsigned>(v);
  } else {
    return v;
  }
}

// An enum field (EnumNames) is written as its value's name; a value without
// one (a writer's out-of-range number) stays a number, so it round-trips.
template <class V>
Json Put(const char* name, const V& v) {
  if constexpr (std::is_same_v<V, uint8_t>) {
    const std::span<const char* const> names = EnumNames(name);
    if (v < names.size()) return names[v];
  }
  return Value(v);
}

#define FS_PUT(f) j[#f] = Put(#f, s.f);

template <class Elem, class Seq>
Json Array(const Seq& seq) {
  Json a = Json::array();
  for (uint32_t i = 0; i < seq._length; ++i)
    a.push_back(ToJson(static_cast<const Elem&>(seq._buffer[i])));
  return a;
}

// ---- reading ----------------------------------------------------------------

[[noreturn]] void Bad(const char* field, const std::string& why) {
  throw std::runtime_error(std::string("field '") + field + "': " + why);
}

const Json& Field(const Json& j, const char* name) {
  if (!j.is_object()) throw std::runtime_error("sample is not a JSON object");
  auto it = j.find(name);
  if (it == j.end()) Bad(name, "missing");
  return *it;
}

template <class V>
void Get(const Json& j, const char* name, V& out) {
  const Json& v = Field(j, name);
  if constexpr (std::is_same_v<V, double>) {
    if (v.is_null()) {
      out = std::numeric_limits<double>::quiet_NaN();
    } else if (v.is_number()) {
      out = v.get<double>();
    } else {
      Bad(name, "not a number");
    }
  } else if constexpr (std::is_same_v<V, bool>) {
    if (!v.is_boolean()) Bad(name, "not a boolean");
    out = v.get<bool>();
  } else if constexpr (std::is_array_v<V>) {
    if (!v.is_string()) Bad(name, "not a string");
    const std::string s = v.get<std::string>();
    if (s.size() >= sizeof out)
      Bad(name, "longer than " + std::to_string(sizeof out - 1) + " characters");
    std::memset(out, 0, sizeof out);
    std::memcpy(out, s.data(), s.size());
  } else {
    static_assert(std::is_integral_v<V>);
    if constexpr (std::is_same_v<V, uint8_t>) {
      // An enum field: its name, or (as recordings made before names were
      // written hold) its number.
      const std::span<const char* const> names = EnumNames(name);
      if (!names.empty() && v.is_string()) {
        const std::string text = v.get<std::string>();
        for (std::size_t i = 0; i < names.size(); ++i) {
          if (text == names[i]) {
            out = static_cast<V>(i);
            return;
          }
        }
        std::string known;
        for (const char* n : names) known += std::string(known.empty() ? "" : ", ") + n;
        Bad(name, "unknown name '" + text.substr(0, 64) + "' (one of " + known + ", or a number)");
      }
    }
    if (!v.is_number_integer()) Bad(name, "not an integer");
    if constexpr (std::is_signed_v<V>) {
      const long long x = v.get<long long>();
      if (x < std::numeric_limits<V>::min() || x > std::numeric_limits<V>::max())
        Bad(name, "out of range");
      out = static_cast<V>(x);
    } else {
      if (v.is_number_unsigned() || v.get<long long>() >= 0) {
        const unsigned long long x = v.get<unsigned long long>();
        if (x > std::numeric_limits<V>::max()) Bad(name, "out of range");
        out = static_cast<V>(x);
      } else {
        Bad(name, "out of range");
      }
    }
  }
}

#define FS_GET(f) Get(j, #f, s.f);

const Json& ArrayField(const Json& j, const char* name, std::size_t bound) {
  const Json& a = Field(j, name);
  if (!a.is_array()) Bad(name, "not an array");
  if (a.size() > bound) Bad(name, "more than " + std::to_string(bound) + " elements");
  return a;
}

void PoseFromJson(const Json& j, formation_msgs_RobotPose& s) {
  FS_ROBOT_POSE(FS_GET)
}
void RelayedFromJson(const Json& j, formation_msgs_RelayedState& s) {
  FS_RELAYED_STATE(FS_GET)
}
void ObstacleFromJson(const Json& j, formation_msgs_Obstacle& s) {
  FS_OBSTACLE(FS_GET)
}
void WaypointFromJson(const Json& j, formation_msgs_Waypoint& s) {
  FS_WAYPOINT(FS_GET)
}

template <class Seq, class Elem>
void PointSequence(Seq& seq, std::vector<Elem>& storage) {
  seq._maximum = static_cast<uint32_t>(storage.size());
  seq._length = static_cast<uint32_t>(storage.size());
  seq._buffer = storage.empty() ? nullptr : storage.data();
  seq._release = false;
}

}  // namespace

Json ToJson(const formation_msgs_RobotPose& s) {
  Json j;
  FS_ROBOT_POSE(FS_PUT)
  return j;
}

Json ToJson(const formation_msgs_RelayedState& s) {
  Json j;
  FS_RELAYED_STATE(FS_PUT)
  return j;
}

Json ToJson(const formation_msgs_WorldTick& s) {
  Json j;
  FS_WORLD_TICK_SCALARS(FS_PUT)
  j["robots"] = Array<formation_msgs_RobotPose>(s.robots);
  j["relayed"] = Array<formation_msgs_RelayedState>(s.relayed);
  return j;
}

Json ToJson(const formation_msgs_RobotOutput& s) {
  Json j;
  FS_ROBOT_OUTPUT(FS_PUT)
  return j;
}

Json ToJson(const formation_msgs_Obstacle& s) {
  Json j;
  FS_OBSTACLE(FS_PUT)
  return j;
}

Json ToJson(const formation_msgs_ObstacleSet& s) {
  Json j;
  j["obstacles"] = Array<formation_msgs_Obstacle>(s.obstacles);
  return j;
}

Json ToJson(const formation_msgs_Waypoint& s) {
  Json j;
  FS_WAYPOINT(FS_PUT)
  return j;
}

Json ToJson(const formation_msgs_Mission& s) {
  Json j;
  FS_MISSION_HEAD(FS_PUT)
  j["waypoints"] = Array<formation_msgs_Waypoint>(s.waypoints);
  FS_MISSION_TAIL(FS_PUT)
  return j;
}

Json ToJson(const formation_msgs_Ready& s) {
  Json j;
  FS_READY(FS_PUT)
  return j;
}

Json KeyJson(const formation_msgs_WorldTick&) {
  return Json::object();
}
Json KeyJson(const formation_msgs_RobotOutput& o) {
  return Json{{"robot_id", o.robot_id}};
}
Json KeyJson(const formation_msgs_ObstacleSet&) {
  return Json::object();
}
Json KeyJson(const formation_msgs_Mission&) {
  return Json::object();
}
Json KeyJson(const formation_msgs_Ready& r) {
  return Json{{"node", Value(r.node)}};
}

void FromJson(const Json& j, Owned<formation_msgs_WorldTick>& out, bool key_only) {
  out = {};
  if (key_only) return;
  auto& s = out.sample;
  FS_WORLD_TICK_SCALARS(FS_GET)
  const Json& a = ArrayField(j, "robots", fields::kWorldTickRobots);
  out.robots.resize(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) PoseFromJson(a[i], out.robots[i]);
  PointSequence(s.robots, out.robots);
  // Recordings made before the relay exchange existed have no "relayed":
  // their ticks are direct-mode ticks, which relay nothing.
  if (j.contains("relayed")) {
    const Json& r = ArrayField(j, "relayed", fields::kWorldTickRelayed);
    out.relayed.resize(r.size());
    for (std::size_t i = 0; i < r.size(); ++i) RelayedFromJson(r[i], out.relayed[i]);
  } else {
    out.relayed.clear();
  }
  PointSequence(s.relayed, out.relayed);
}

void FromJson(const Json& j, Owned<formation_msgs_RobotOutput>& out, bool key_only) {
  out = {};
  auto& s = out.sample;
  if (key_only) {
    Get(j, "robot_id", s.robot_id);
    return;
  }
  FS_ROBOT_OUTPUT(FS_GET)
}

void FromJson(const Json& j, Owned<formation_msgs_ObstacleSet>& out, bool key_only) {
  out = {};
  if (key_only) return;
  const Json& a = ArrayField(j, "obstacles", fields::kObstacles);
  out.obstacles.resize(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) ObstacleFromJson(a[i], out.obstacles[i]);
  PointSequence(out.sample.obstacles, out.obstacles);
}

void FromJson(const Json& j, Owned<formation_msgs_Mission>& out, bool key_only) {
  out = {};
  if (key_only) return;
  auto& s = out.sample;
  FS_MISSION_HEAD(FS_GET)
  const Json& a = ArrayField(j, "waypoints", fields::kWaypoints);
  out.waypoints.resize(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) WaypointFromJson(a[i], out.waypoints[i]);
  PointSequence(s.waypoints, out.waypoints);
  FS_MISSION_TAIL(FS_GET)
}

void FromJson(const Json& j, Owned<formation_msgs_Ready>& out, bool key_only) {
  out = {};
  auto& s = out.sample;
  if (key_only) {
    Get(j, "node", s.node);
    return;
  }
  FS_READY(FS_GET)
}

}  // namespace formation::spy
