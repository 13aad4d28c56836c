// The topic JSON Schemas (tools/formation_spy/schema.hpp): every sample
// ToJson writes validates against its topic's schema, the schema lists
// exactly the keys ToJson writes (in the same order), and the validator used
// here rejects samples that break the schema (so the validation can fail).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "codec.hpp"
#include "project_topics.hpp"
#include "schema.hpp"

namespace formation::spy {
namespace {

/// An integer JSON value, signed or unsigned, exactly (int64 and uint64 bounds).
__int128 Int(const Json& x) {
  return x.is_number_unsigned() ? static_cast<__int128>(x.get<unsigned long long>())
                                : static_cast<__int128>(x.get<long long>());
}

/// A small validator for the subset of JSON Schema the topic schemas use:
/// type (string or list), properties, required, items, maxItems, maxLength,
/// minimum, maximum, enum, anyOf. Returns "" if `v` is valid, else the first
/// problem with its JSON path.
std::string Validate(const Json& schema, const Json& v, const std::string& path = "$") {
  if (schema.contains("anyOf")) {
    std::string problems;
    for (const Json& alternative : schema["anyOf"]) {
      const std::string e = Validate(alternative, v, path);
      if (e.empty()) return Validate(Json::object(), v, path);
      problems += (problems.empty() ? "" : "; ") + e;
    }
    return path + ": matches no alternative (" + problems + ")";
  }
  if (schema.contains("enum")) {
    bool listed = false;
    for (const Json& e : schema["enum"]) listed = listed || e == v;
    if (!listed) return path + ": " + v.dump() + " is not one of " + schema["enum"].dump();
  }
  if (schema.contains("type")) {
    std::vector<std::string> types;
    if (schema["type"].is_array()) {
      for (const auto& t : schema["type"]) types.push_back(t.get<std::string>());
    } else {
      types.push_back(schema["type"].get<std::string>());
    }
    bool ok = false;
    for (const auto& t : types) {
      ok = ok || (t == "object" && v.is_object()) || (t == "array" && v.is_array()) ||
           (t == "string" && v.is_string()) || (t == "boolean" && v.is_boolean()) ||
           (t == "null" && v.is_null()) || (t == "number" && v.is_number()) ||
           (t == "integer" && v.is_number_integer());
    }
    if (!ok) return path + ": " + v.type_name() + " is not of type " + schema["type"].dump();
  }
  if (v.is_object()) {
    if (schema.contains("required")) {
      for (const auto& r : schema["required"])
        if (!v.contains(r.get<std::string>())) return path + ": missing " + r.dump();
    }
    if (schema.contains("properties")) {
      for (auto it = v.begin(); it != v.end(); ++it) {
        if (!schema["properties"].contains(it.key())) continue;
        const std::string e =
            Validate(schema["properties"][it.key()], it.value(), path + "." + it.key());
        if (!e.empty()) return e;
      }
    }
  }
  if (v.is_array()) {
    if (schema.contains("maxItems") && v.size() > schema["maxItems"].get<std::size_t>())
      return path + ": more than " + schema["maxItems"].dump() + " items";
    if (schema.contains("items")) {
      for (std::size_t i = 0; i < v.size(); ++i) {
        const std::string e = Validate(schema["items"], v[i], path + "[" + std::to_string(i) + "]");
        if (!e.empty()) return e;
      }
    }
  }
  if (v.is_string() && schema.contains("maxLength") &&
      v.get<std::string>().size() > schema["maxLength"].get<std::size_t>())
    return path + ": longer than " + schema["maxLength"].dump();
  if (v.is_number_integer()) {
    if (schema.contains("minimum") && Int(v) < Int(schema["minimum"]))
      return path + ": below minimum " + schema["minimum"].dump();
    if (schema.contains("maximum") && Int(v) > Int(schema["maximum"]))
      return path + ": above maximum " + schema["maximum"].dump();
  }
  return "";
}

std::vector<std::string> Keys(const Json& object) {
  std::vector<std::string> keys;
  for (auto it = object.begin(); it != object.end(); ++it) keys.push_back(it.key());
  return keys;
}

/// Samples with extreme values of every field type: each one is written by
/// ToJson and must validate.
struct Samples {
  formation_msgs_RobotPose poses[2] = {
      {std::numeric_limits<int32_t>::min(), true, 0.5, -0.25, 3.0, 0.1, -0.1},
      {std::numeric_limits<int32_t>::max(), false, std::numeric_limits<double>::quiet_NaN(),
       std::numeric_limits<double>::infinity(), 0, 0, 0}};
  formation_msgs_Obstacle obstacles[2] = {{0, 0, 1, 2, 0.5, 0.5, 0, 0.3},
                                          {-7, 255, 1, 2, 0, 0, 0.7, 0.2}};
  formation_msgs_Waypoint waypoints[3] = {{1, 2}, {3.5, -4.25}, {0, 0}};
  formation_msgs_RelayedState relayed[1] = {{2, std::numeric_limits<int64_t>::max() - 1, 1, -2,
                                             std::numeric_limits<double>::quiet_NaN(), 0}};
  formation_msgs_WorldTick tick{};
  formation_msgs_RobotOutput output{};
  formation_msgs_ObstacleSet set{};
  formation_msgs_Mission mission{};
  formation_msgs_Ready ready{};

  Samples() {
    tick.step = std::numeric_limits<int64_t>::max();
    tick.time_s = 0.1 + 0.2;
    tick.robots._length = tick.robots._maximum = 2;
    tick.robots._buffer = poses;
    tick.relayed._length = tick.relayed._maximum = 1;
    tick.relayed._buffer = relayed;
    output.robot_id = 3;
    output.step = std::numeric_limits<int64_t>::min();
    output.nav_x_m = -std::numeric_limits<double>::infinity();
    output.waypoint_index = -1;
    output.zone_phase = 255;
    output.mode = 2;
    output.inside_mask = 0xFFFF;
    output.batch_started = true;
    set.obstacles._length = set.obstacles._maximum = 2;
    set.obstacles._buffer = obstacles;
    mission.valid_from_step = 5;
    mission.law_kind = 3;
    mission.waypoints._length = mission.waypoints._maximum = 3;
    mission.waypoints._buffer = waypoints;
    mission.centre_y0_m = std::numeric_limits<double>::quiet_NaN();
    std::memset(ready.node, 'n', 64);  // the longest node name the IDL allows
    std::strcpy(ready.role, "robot");
    ready.robot_id = -1;
    ready.pid = 4711;
  }
};

struct TopicCase {
  std::string topic;
  Json sample;
};

std::vector<TopicCase> Cases(const Samples& s) {
  return {{"formation/world_tick", ToJson(s.tick)},
          {"formation/robot_output", ToJson(s.output)},
          {"formation/obstacles", ToJson(s.set)},
          {"formation/mission", ToJson(s.mission)},
          {"formation/ready", ToJson(s.ready)}};
}

TEST(SpySchema, EveryProjectTopicHasAnObjectSchemaTitledWithItsType) {
  for (const TopicSpec& spec : ProjectTopics()) {
    const Json schema = TopicJsonSchema(spec.name);
    EXPECT_EQ(schema["$schema"], "https://json-schema.org/draft/2020-12/schema");
    EXPECT_EQ(schema["type"], "object");
    EXPECT_EQ(schema["title"], std::string(spec.type_name)) << spec.name;
    EXPECT_EQ(Keys(schema["properties"]), schema["required"].get<std::vector<std::string>>());
  }
}

TEST(SpySchema, UnknownTopicIsRejected) {
  EXPECT_THROW(TopicJsonSchema("formation/nope"), SpyError);
  EXPECT_THROW(TopicJsonSchema(""), SpyError);
}

TEST(SpySchema, ToJsonOutputValidatesAndHasExactlyTheSchemaKeys) {
  const Samples s;
  for (const TopicCase& c : Cases(s)) {
    const Json schema = TopicJsonSchema(c.topic);
    EXPECT_EQ(Validate(schema, c.sample), "") << c.topic << ": " << c.sample.dump();
    EXPECT_EQ(Keys(c.sample), Keys(schema["properties"])) << c.topic;
  }
  // Nested element objects have exactly the keys of their item schemas too.
  const Json tick = TopicJsonSchema("formation/world_tick");
  EXPECT_EQ(Keys(ToJson(s.poses[0])), Keys(tick["properties"]["robots"]["items"]["properties"]));
  EXPECT_EQ(Keys(ToJson(s.relayed[0])), Keys(tick["properties"]["relayed"]["items"]["properties"]));
  const Json set = TopicJsonSchema("formation/obstacles");
  EXPECT_EQ(Keys(ToJson(s.obstacles[0])),
            Keys(set["properties"]["obstacles"]["items"]["properties"]));
  const Json mission = TopicJsonSchema("formation/mission");
  EXPECT_EQ(Keys(ToJson(s.waypoints[0])),
            Keys(mission["properties"]["waypoints"]["items"]["properties"]));
}

TEST(SpySchema, ValidatorRejectsSamplesThatBreakTheSchema) {
  const Samples s;
  const Json out_schema = TopicJsonSchema("formation/robot_output");
  Json bad = ToJson(s.output);
  bad.erase("tau_left_Nm");
  EXPECT_NE(Validate(out_schema, bad), "");
  bad = ToJson(s.output);
  bad["zone_phase"] = 256;  // uint8
  EXPECT_NE(Validate(out_schema, bad), "");
  bad["zone_phase"] = -1;
  EXPECT_NE(Validate(out_schema, bad), "");
  bad = ToJson(s.output);
  bad["robot_id"] = 1.5;  // not an integer
  EXPECT_NE(Validate(out_schema, bad), "");
  bad = ToJson(s.output);
  bad["batch_started"] = 1;
  EXPECT_NE(Validate(out_schema, bad), "");

  const Json ready_schema = TopicJsonSchema("formation/ready");
  Json r = ToJson(s.ready);
  r["node"] = std::string(65, 'x');  // string<64>
  EXPECT_NE(Validate(ready_schema, r), "");

  const Json tick_schema = TopicJsonSchema("formation/world_tick");
  Json t = ToJson(s.tick);
  t["robots"][1]["x_m"] = "1.0";
  EXPECT_NE(Validate(tick_schema, t), "");
  t = ToJson(s.tick);
  t["relayed"][0]["step"] = 0.5;  // int64
  EXPECT_NE(Validate(tick_schema, t), "");
  t = ToJson(s.tick);
  t.erase("relayed");
  EXPECT_NE(Validate(tick_schema, t), "");

  bad = ToJson(s.output);
  bad["mode"] = "sideways";  // not a mode's name
  EXPECT_NE(Validate(out_schema, bad), "");

  const Json set_schema = TopicJsonSchema("formation/obstacles");
  Json o = {{"obstacles", Json::array()}};
  for (int i = 0; i < 17; ++i) o["obstacles"].push_back(ToJson(s.obstacles[0]));  // bound 16
  EXPECT_NE(Validate(set_schema, o), "");
}

TEST(SpySchema, EnumFieldsAreNamesOrNumbersWithoutName) {
  // Named values validate as names; a value without a name (shape 255 of
  // the second obstacle, zone_phase 255) as its number.
  const Samples s;
  const Json out = ToJson(s.output);
  EXPECT_EQ(out["mode"], "heading");
  EXPECT_EQ(out["zone_phase"], 255);
  const Json set = ToJson(s.set);
  EXPECT_EQ(set["obstacles"][0]["shape"], "rectangle");
  EXPECT_EQ(set["obstacles"][1]["shape"], 255);
  EXPECT_EQ(ToJson(s.mission)["law_kind"], "waypoints");
  const Json schema = TopicJsonSchema("formation/robot_output");
  Json j = out;
  j["mode"] = 1;  // a number is still valid (recordings made before names)
  EXPECT_EQ(Validate(schema, j), "");
  j["zone_phase"] = "inside";
  EXPECT_EQ(Validate(schema, j), "");
  Owned<formation_msgs_RobotOutput> back;
  ASSERT_NO_THROW(FromJson(j, back));
  EXPECT_EQ(back.sample.mode, 1);
  EXPECT_EQ(back.sample.zone_phase, 1);
  j["zone_phase"] = "Inside";  // names are exact
  EXPECT_NE(Validate(schema, j), "");
  EXPECT_THROW(FromJson(j, back), std::runtime_error);
}

TEST(SpySchema, SchemaAndDecoderAgreeOnRanges) {
  // What the schema calls out of range the decoder (FromJson) rejects too.
  const Samples s;
  const Json schema = TopicJsonSchema("formation/robot_output");
  const Json& inside_mask = schema["properties"]["inside_mask"];
  Json j = ToJson(s.output);
  j["inside_mask"] = inside_mask["maximum"].get<unsigned long long>() + 1;
  EXPECT_NE(Validate(schema, j), "");
  Owned<formation_msgs_RobotOutput> back;
  EXPECT_THROW(FromJson(j, back), std::runtime_error);
  j["inside_mask"] = inside_mask["maximum"];
  EXPECT_EQ(Validate(schema, j), "");
  EXPECT_NO_THROW(FromJson(j, back));
}

}  // namespace
}  // namespace formation::spy
