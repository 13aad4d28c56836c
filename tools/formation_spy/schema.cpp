#include "schema.hpp"

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <type_traits>

#include "codec.hpp"
#include "codec_fields.hpp"
#include "formation.h"
#include "project_topics.hpp"

namespace formation::spy {
namespace {

/// The schema of one field whose C type (in the idlc-generated struct) is V,
/// matching codec.cpp's Value(): doubles are numbers or null, booleans
/// booleans, char[N+1] strings of at most N characters, integers integers
/// within the range of V; an enum field (EnumNames) one of its names or, for
/// a value without a name, an integer of V's range.
template <class V>
Json FieldSchema(const char* name) {
  if constexpr (std::is_same_v<V, double>) {
    return Json{{"type", Json::array({"number", "null"})}};
  } else if constexpr (std::is_same_v<V, bool>) {
    return Json{{"type", "boolean"}};
  } else if constexpr (std::is_array_v<V>) {
    static_assert(std::is_same_v<std::remove_extent_t<V>, char>);
    return Json{{"type", "string"}, {"maxLength", std::extent_v<V> - 1}};
  } else {
    static_assert(std::is_integral_v<V>);
    Json integer{{"type", "integer"},
                 {"minimum", static_cast<long long>(std::numeric_limits<V>::min())},
                 {"maximum", static_cast<unsigned long long>(std::numeric_limits<V>::max())}};
    const std::span<const char* const> names = EnumNames(name);
    if (names.empty()) return integer;
    Json list = Json::array();
    for (const char* n : names) list.push_back(n);
    return Json{{"anyOf", Json::array({Json{{"type", "string"}, {"enum", list}}, integer})}};
  }
}

/// An object schema under construction: properties in IDL order, every
/// property required.
struct ObjectSchema {
  Json properties = Json::object();
  Json required = Json::array();

  void Add(const char* name, Json schema) {
    properties[name] = std::move(schema);
    required.push_back(name);
  }
  Json Done(std::string_view title) const {
    return Json{{"title", std::string(title)},
                {"type", "object"},
                {"properties", properties},
                {"required", required}};
  }
};

Json ArrayOf(Json items, std::size_t max_items) {
  return Json{{"type", "array"}, {"items", std::move(items)}, {"maxItems", max_items}};
}

// S is the struct whose field list is expanded (a local alias in each function).
#define FS_SCHEMA(f) o.Add(#f, FieldSchema<decltype(S::f)>(#f));

Json PoseSchema() {
  using S = formation_msgs_RobotPose;
  ObjectSchema o;
  FS_ROBOT_POSE(FS_SCHEMA)
  return o.Done("formation_msgs::RobotPose");
}

Json RelayedStateSchema() {
  using S = formation_msgs_RelayedState;
  ObjectSchema o;
  FS_RELAYED_STATE(FS_SCHEMA)
  return o.Done("formation_msgs::RelayedState");
}

Json ObstacleSchema() {
  using S = formation_msgs_Obstacle;
  ObjectSchema o;
  FS_OBSTACLE(FS_SCHEMA)
  return o.Done("formation_msgs::Obstacle");
}

Json WaypointSchema() {
  using S = formation_msgs_Waypoint;
  ObjectSchema o;
  FS_WAYPOINT(FS_SCHEMA)
  return o.Done("formation_msgs::Waypoint");
}

Json WorldTickSchema() {
  using S = formation_msgs_WorldTick;
  ObjectSchema o;
  FS_WORLD_TICK_SCALARS(FS_SCHEMA)
  o.Add("robots", ArrayOf(PoseSchema(), fields::kWorldTickRobots));
  o.Add("relayed", ArrayOf(RelayedStateSchema(), fields::kWorldTickRelayed));
  return o.Done("formation_msgs::WorldTick");
}

Json RobotOutputSchema() {
  using S = formation_msgs_RobotOutput;
  ObjectSchema o;
  FS_ROBOT_OUTPUT(FS_SCHEMA)
  return o.Done("formation_msgs::RobotOutput");
}

Json ObstacleSetSchema() {
  ObjectSchema o;
  o.Add("obstacles", ArrayOf(ObstacleSchema(), fields::kObstacles));
  return o.Done("formation_msgs::ObstacleSet");
}

Json MissionSchema() {
  using S = formation_msgs_Mission;
  ObjectSchema o;
  FS_MISSION_HEAD(FS_SCHEMA)
  o.Add("waypoints", ArrayOf(WaypointSchema(), fields::kWaypoints));
  FS_MISSION_TAIL(FS_SCHEMA)
  return o.Done("formation_msgs::Mission");
}

Json ReadySchema() {
  using S = formation_msgs_Ready;
  ObjectSchema o;
  FS_READY(FS_SCHEMA)
  return o.Done("formation_msgs::Ready");
}

#undef FS_SCHEMA

}  // namespace

Json TopicJsonSchema(std::string_view topic) {
  Json body;
  if (topic == "formation/world_tick") {
    body = WorldTickSchema();
  } else if (topic == "formation/robot_output") {
    body = RobotOutputSchema();
  } else if (topic == "formation/obstacles") {
    body = ObstacleSetSchema();
  } else if (topic == "formation/mission") {
    body = MissionSchema();
  } else if (topic == "formation/ready") {
    body = ReadySchema();
  } else {
    throw SpyError(kUsage, "no JSON Schema for topic '" + std::string(topic) +
                               "' (project topics: " + ProjectTopicNames() + ")");
  }
  Json schema{{"$schema", "https://json-schema.org/draft/2020-12/schema"}};
  for (auto it = body.begin(); it != body.end(); ++it) schema[it.key()] = it.value();
  return schema;
}

}  // namespace formation::spy
