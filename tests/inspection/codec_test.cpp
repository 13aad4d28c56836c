// formation_spy's JSON codec (tools/formation_spy/codec.hpp): every project
// type survives sample -> JSON -> text -> JSON -> sample bit for bit, and bad
// input is rejected with the field's name.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "codec.hpp"
#include "project_topics.hpp"

namespace formation::spy {
namespace {

template <class T>
Owned<T> RoundTrip(const T& sample) {
  const std::string text = ToJson(sample).dump();
  Owned<T> back;
  FromJson(Json::parse(text), back);
  return back;
}

bool SameBits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

TEST(SpyCodec, RobotOutputRoundTripsBitForBit) {
  formation_msgs_RobotOutput o{};
  o.robot_id = 7;
  o.step = 1234567890123LL;
  o.time_s = 0.1 + 0.2;  // not representable in few digits
  o.nav_x_m = -1.0 / 3.0;
  o.nav_vy_mps = 5e-324;  // smallest subnormal
  o.centre_x_m = 1.7976931348623157e308;
  o.waypoint_index = -1;
  o.zone_phase = 2;
  o.mode = 1;
  o.tau_left_Nm = -0.0;
  o.inside_mask = 0xFFFF;
  o.batch_started = true;
  const auto back = RoundTrip(o);
  EXPECT_EQ(back.sample.robot_id, 7);
  EXPECT_EQ(back.sample.step, o.step);
  EXPECT_TRUE(SameBits(back.sample.time_s, o.time_s));
  EXPECT_TRUE(SameBits(back.sample.nav_x_m, o.nav_x_m));
  EXPECT_TRUE(SameBits(back.sample.nav_vy_mps, o.nav_vy_mps));
  EXPECT_TRUE(SameBits(back.sample.centre_x_m, o.centre_x_m));
  EXPECT_TRUE(SameBits(back.sample.tau_left_Nm, o.tau_left_Nm));
  EXPECT_EQ(back.sample.waypoint_index, -1);
  EXPECT_EQ(back.sample.zone_phase, 2);
  EXPECT_EQ(back.sample.mode, 1);
  EXPECT_EQ(back.sample.inside_mask, 0xFFFF);
  EXPECT_TRUE(back.sample.batch_started);
  EXPECT_EQ(std::memcmp(&back.sample, &o, sizeof o), 0);
}

TEST(SpyCodec, EnumsAreWrittenByNameAndReadByNameOrNumber) {
  formation_msgs_Mission m{};
  for (uint8_t kind = 0; kind < 4; ++kind) {
    m.law_kind = kind;
    const Json j = ToJson(m);
    ASSERT_TRUE(j["law_kind"].is_string()) << j["law_kind"];
    EXPECT_EQ(j["law_kind"], EnumNames("law_kind")[kind]);
    Owned<formation_msgs_Mission> back;
    FromJson(j, back);
    EXPECT_EQ(back.sample.law_kind, kind);
  }
  m.law_kind = 3;
  EXPECT_EQ(ToJson(m)["law_kind"], "waypoints");
  // The number is still accepted (recordings written before names were).
  Json j = ToJson(m);
  j["law_kind"] = 2;
  Owned<formation_msgs_Mission> back;
  FromJson(j, back);
  EXPECT_EQ(back.sample.law_kind, 2);
  // A value without a name (another writer's) is written as its number and
  // reads back to itself.
  m.law_kind = 200;
  EXPECT_EQ(ToJson(m)["law_kind"], 200);
  EXPECT_EQ(RoundTrip(m).sample.law_kind, 200);
  // An unknown name is an error naming the field and the names.
  j["law_kind"] = "spiral";
  try {
    FromJson(j, back);
    FAIL() << "accepted law_kind 'spiral'";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("law_kind"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("waypoints"), std::string::npos) << e.what();
  }
  formation_msgs_RobotOutput o{};
  o.mode = 2;
  o.zone_phase = 1;
  EXPECT_EQ(ToJson(o)["mode"], "heading");
  EXPECT_EQ(ToJson(o)["zone_phase"], "inside");
  formation_msgs_Obstacle ob{};
  ob.shape = 1;
  EXPECT_EQ(ToJson(ob)["shape"], "circle");
  // Fields that are no enum keep their numbers.
  EXPECT_TRUE(EnumNames("robot_id").empty());
  EXPECT_TRUE(ToJson(o)["inside_mask"].is_number());
}

TEST(SpyCodec, FieldNamesAreTheIdlOnesInIdlOrder) {
  formation_msgs_RobotOutput o{};
  const Json j = ToJson(o);
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  ASSERT_EQ(keys.size(), 24u);
  EXPECT_EQ(keys.front(), "robot_id");
  EXPECT_EQ(keys[1], "step");
  EXPECT_EQ(keys.back(), "batch_started");
}

TEST(SpyCodec, NonFiniteDoublesBecomeNullAndReadBackAsNan) {
  formation_msgs_RobotOutput o{};
  o.nav_x_m = std::numeric_limits<double>::quiet_NaN();
  o.nav_y_m = std::numeric_limits<double>::infinity();
  const Json j = ToJson(o);
  EXPECT_TRUE(j["nav_x_m"].is_null());
  EXPECT_TRUE(j["nav_y_m"].is_null());
  const auto back = RoundTrip(o);
  EXPECT_TRUE(std::isnan(back.sample.nav_x_m));
}

TEST(SpyCodec, SequencesAndStrings) {
  formation_msgs_RobotPose poses[3] = {{1, true, 0.5, -0.25, 3.0, 0.1, -0.1},
                                       {2, false, 1, 2, 3, 4, 5},
                                       {3, true, -1e-9, 1e9, 0, 0, 0}};
  formation_msgs_WorldTick t{};
  t.step = 42;
  t.time_s = 0.42;
  t.robots._length = t.robots._maximum = 3;
  t.robots._buffer = poses;
  formation_msgs_RelayedState relayed[2] = {{1, 41, 0.5, -0.25, 1e-300, -0.0},
                                            {3, 41, -1e9, 7.0, 0.1, 0.2}};
  t.relayed._length = t.relayed._maximum = 2;
  t.relayed._buffer = relayed;
  const auto back = RoundTrip(t);
  ASSERT_EQ(back.sample.relayed._length, 2u);
  for (int i = 0; i < 2; ++i) {
    const formation_msgs_RelayedState& a = back.sample.relayed._buffer[i];
    const formation_msgs_RelayedState& b = relayed[i];
    EXPECT_EQ(a.robot_id, b.robot_id);
    EXPECT_EQ(a.step, b.step);
    EXPECT_TRUE(SameBits(a.nav_x_m, b.nav_x_m) && SameBits(a.nav_y_m, b.nav_y_m) &&
                SameBits(a.nav_vx_mps, b.nav_vx_mps) && SameBits(a.nav_vy_mps, b.nav_vy_mps));
  }
  ASSERT_EQ(back.sample.robots._length, 3u);
  for (int i = 0; i < 3; ++i) {  // field by field: the padding of `poses` is not initialised
    const formation_msgs_RobotPose& a = back.sample.robots._buffer[i];
    const formation_msgs_RobotPose& b = poses[i];
    EXPECT_EQ(a.robot_id, b.robot_id);
    EXPECT_EQ(a.active, b.active);
    EXPECT_TRUE(SameBits(a.x_m, b.x_m) && SameBits(a.y_m, b.y_m) &&
                SameBits(a.theta_rad, b.theta_rad) && SameBits(a.v_mps, b.v_mps) &&
                SameBits(a.omega_radps, b.omega_radps));
  }

  formation_msgs_Waypoint wps[2] = {{1, 2}, {3.5, -4.25}};
  formation_msgs_Mission m{};
  m.valid_from_step = 5;
  m.alpha_m = 3;
  m.law_kind = 3;
  m.waypoints._length = m.waypoints._maximum = 2;
  m.waypoints._buffer = wps;
  m.centre_y0_m = -2;
  const auto mb = RoundTrip(m);
  ASSERT_EQ(mb.sample.waypoints._length, 2u);
  EXPECT_EQ(mb.sample.waypoints._buffer[1].y_m, -4.25);
  EXPECT_EQ(mb.sample.centre_y0_m, -2);
  EXPECT_EQ(mb.sample.law_kind, 3);

  formation_msgs_Ready r{};
  std::strcpy(r.node, "robot_3");
  std::strcpy(r.role, "robot");
  r.robot_id = 3;
  r.pid = 4711;
  const Json rj = ToJson(r);
  EXPECT_EQ(rj["node"], "robot_3");
  EXPECT_EQ(KeyJson(r), Json({{"node", "robot_3"}}));
  const auto rb = RoundTrip(r);
  EXPECT_STREQ(rb.sample.node, "robot_3");
  EXPECT_EQ(rb.sample.pid, 4711);
}

TEST(SpyCodec, TickWithoutRelayedFieldIsADirectModeTick) {
  // What recordings made before the relay exchange hold.
  formation_msgs_RobotPose pose{1, true, 0.5, -0.25, 3.0, 0.1, -0.1};
  formation_msgs_WorldTick t{};
  t.step = 7;
  t.robots._length = t.robots._maximum = 1;
  t.robots._buffer = &pose;
  Json j = ToJson(t);
  ASSERT_TRUE(j.contains("relayed"));
  j.erase("relayed");
  Owned<formation_msgs_WorldTick> back;
  ASSERT_NO_THROW(FromJson(j, back));
  EXPECT_EQ(back.sample.step, 7);
  EXPECT_EQ(back.sample.robots._length, 1u);
  EXPECT_EQ(back.sample.relayed._length, 0u);
  // A present but malformed one is still an error.
  j["relayed"] = 3;
  EXPECT_THROW(FromJson(j, back), std::exception);
}

TEST(SpyCodec, StringsThatAreNotUtf8AreEscapedNotFatal) {
  // A stranger's Ready sample: a lone continuation byte, a truncated
  // two-byte sequence and a control character in its node name.
  formation_msgs_Ready r{};
  std::strcpy(r.node, "robot\x80_\xc3");
  std::strcpy(r.role, "tool\x1b[2J");
  std::string text;
  ASSERT_NO_THROW(text = ToJson(r).dump());  // nlohmann throws on invalid UTF-8
  const Json back = Json::parse(text);
  EXPECT_EQ(back["node"], "robot\\x80_\\xc3");
  EXPECT_EQ(back["role"], "tool\\x1b[2J");
  // Printable names pass unchanged.
  std::strcpy(r.node, "robot_3");
  EXPECT_EQ(ToJson(r)["node"], "robot_3");
}

TEST(SpyCodec, BadInputNamesTheField) {
  Owned<formation_msgs_RobotOutput> o;
  Json j = ToJson(formation_msgs_RobotOutput{});
  j.erase("tau_left_Nm");
  try {
    FromJson(j, o);
    FAIL() << "accepted a sample without tau_left_Nm";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("tau_left_Nm"), std::string::npos) << e.what();
  }
  j = ToJson(formation_msgs_RobotOutput{});
  j["zone_phase"] = 300;
  EXPECT_THROW(FromJson(j, o), std::runtime_error);
  j["zone_phase"] = "1";
  EXPECT_THROW(FromJson(j, o), std::runtime_error);

  Owned<formation_msgs_Ready> r;
  Json rj = ToJson(formation_msgs_Ready{});
  rj["node"] = std::string(65, 'x');
  EXPECT_THROW(FromJson(rj, r), std::runtime_error);

  Owned<formation_msgs_ObstacleSet> s;
  Json sj = {{"obstacles", Json::array()}};
  for (int i = 0; i < 17; ++i) sj["obstacles"].push_back(ToJson(formation_msgs_Obstacle{}));
  EXPECT_THROW(FromJson(sj, s), std::runtime_error);  // bound 16
}

TEST(SpyTopics, NamesTypesAndFiles) {
  ASSERT_EQ(ProjectTopics().size(), 5u);
  EXPECT_EQ(FindProjectTopic("formation/world_tick")->type_name, "formation_msgs::WorldTick");
  EXPECT_EQ(FindProjectTopic("formation/ready")->type_name, "formation_msgs::Ready");
  EXPECT_EQ(FindProjectTopic("DDSPerfRDataKS"), nullptr);
  EXPECT_EQ(RecordingFileName("formation/robot_output"), "formation_robot_output.jsonl");
}

}  // namespace
}  // namespace formation::spy
