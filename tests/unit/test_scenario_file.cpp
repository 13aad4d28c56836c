// Scenario files: every paper scenario loads; every kind of bad input is
// rejected with a message naming the file, the line and the key.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "formation_io/scenario_file.hpp"
#include "scenario_text.hpp"
#include "test_support.hpp"

namespace formation::io {
namespace {

using namespace scenario_text;

TEST(ScenarioFile, ValidTextLoadsWithDefaults) {
  const Scenario s = ParseScenario(kValid, "ok.yaml");
  EXPECT_EQ(s.robots.size(), 2u);
  EXPECT_DOUBLE_EQ(s.navigation.formation.k_sk, ScaledAttractionGain(1.0));
  EXPECT_DOUBLE_EQ(s.navigation.formation.k_r, ScaledRepulsionGain(1.0));
  EXPECT_DOUBLE_EQ(s.navigation.agent.extra_damping_Nspm, 9.0);
  EXPECT_EQ(s.StepCount(), 200);
}

TEST(ScenarioFile, EveryShippedScenarioLoads) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::SourcePath("scenarios"))) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    EXPECT_NO_THROW(LoadScenario(entry.path().string()));
    ++count;
  }
  EXPECT_GE(count, 6);
}

struct BadCase {
  const char* name;
  std::string text;
  std::vector<std::string> expected;  ///< substrings of the message
};

/// Shown as the case's name (ctest lists the parameter with the test).
void PrintTo(const BadCase& c, std::ostream* os) {
  *os << c.name;
}

class BadScenario : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadScenario, IsRejectedWithFileLineAndKey) {
  const BadCase& c = GetParam();
  const std::string message = ErrorOf(c.text);
  ASSERT_FALSE(message.empty()) << "accepted: " << c.text;
  EXPECT_EQ(message.rfind("bad.yaml:", 0), 0u) << message;
  for (const std::string& part : c.expected) {
    EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadScenario,
    ::testing::Values(BadCase{"unknown_key",
                              Edit("duration_s: 2.0", "duration_s: 2.0\nduraton_s: 3"),
                              {":3:1:", "duraton_s", "unknown key"}},
                      BadCase{"nested_unknown_key",
                              Edit("{alpha_m: 1.0}", "{alpha_m: 1.0, ksk: 3}"),
                              {":3:", "formation.ksk", "unknown key"}},
                      BadCase{"wrong_type",
                              Edit("duration_s: 2.0", "duration_s: long"),
                              {":2:", "duration_s", "expected a number"}},
                      BadCase{"out_of_range",
                              Edit("{alpha_m: 1.0}", "{alpha_m: -1.0}"),
                              {":3:", "formation.alpha_m", "out of range"}},
                      BadCase{"not_finite",
                              Edit("{alpha_m: 1.0}", "{alpha_m: .nan}"),
                              {":3:", "formation.alpha_m", "finite"}},
                      BadCase{"infinite_position",
                              Edit("[0, 2]", "[.inf, 2]"),
                              {":9:", "robots[0].position_m[0]", "finite"}},
                      BadCase{"too_few_robots",
                              Edit("  - {id: 2, position_m: [1, 2]}\n", ""),
                              {"robots", "too few robots"}},
                      BadCase{"duplicate_ids",
                              Edit("{id: 2,", "{id: 1,"),
                              {":10:", "robots[1].id", "duplicate robot id 1"}},
                      BadCase{"inside_obstacle",
                              Edit("[1, 2]", "[5.2, 4.9]"),
                              {":10:", "robots[1].position_m", "inside obstacle 1"}},
                      BadCase{"bad_enum",
                              Edit("shape: circle", "shape: hexagon"),
                              {":7:", "obstacles[0].shape", "rectangle, circle"}},
                      BadCase{"vector_shape",
                              Edit("[0, 0]", "[0, 0, 1]"),
                              {":5:", "centre.position_m", "expected [x, y]"}},
                      BadCase{"fault_unknown_robot",
                              std::string(kValid) + "faults:\n  - {robot_id: 7, time_s: 1}\n",
                              {":12:", "faults[0].robot_id", "no robot with id 7"}},
                      BadCase{"fault_after_end",
                              std::string(kValid) + "faults:\n  - {robot_id: 1, time_s: 9}\n",
                              {":12:", "faults[0].time_s", "out of range"}},
                      BadCase{"syntax", Edit("robots:", "robots: [unclosed"), {"bad.yaml:"}},
                      BadCase{"zero_sample_time",
                              Edit("duration_s: 2.0", "duration_s: 2.0\nsample_time_s: 0"),
                              {":3:", "sample_time_s", "out of range"}},
                      // Fuzz findings (tests/fuzz/README.md): F1, F3, F4.
                      BadCase{"robot_id_past_the_bound",
                              Edit("{id: 2,", "{id: 1024000,"),
                              {":10:", "robots[1].id", "out of range"}},
                      BadCase{"fault_robot_id_past_the_bound",
                              std::string(kValid) + "faults:\n  - {robot_id: 1024000, time_s: 1}\n",
                              {":12:", "faults[0].robot_id", "out of range"}},
                      BadCase{"non_scalar_key",
                              Edit("{alpha_m: 1.0}", "{alpha_m: 1.0, {a: b}: 1}"),
                              {":3:", "formation.?", "plain name"}},
                      BadCase{"centre_escape_gain_negative",
                              Edit("{alpha_m: 1.0}", "{alpha_m: 1.0, centre_escape_gain: -1}"),
                              {":3:", "formation.centre_escape_gain", "out of range"}},
                      BadCase{"centre_escape_radius_zero",
                              Edit("{alpha_m: 1.0}", "{alpha_m: 1.0, centre_escape_radius: 0}"),
                              {":3:", "formation.centre_escape_radius", "out of range"}},
                      BadCase{"centre_escape_radius_beyond_r_star",
                              Edit("{alpha_m: 1.0}", "{alpha_m: 1.0, centre_escape_radius: 1.5}"),
                              {":3:", "formation.centre_escape_radius", "out of range"}},
                      BadCase{"default_waypoint_period_below_one_sample",
                              Edit("duration_s: 2.0", "duration_s: 2.0\nsample_time_s: 0.5"),
                              {"schedule.waypoint_period_s", "shorter than one sample"}}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return info.param.name; });

TEST(ScenarioFile, CentreEscapeIsOffByDefaultAndParsed) {
  const Scenario off = ParseScenario(kValid, "ok.yaml");
  EXPECT_EQ(off.navigation.centre_escape.gain, 0.0);
  EXPECT_EQ(off.navigation.centre_escape.radius_fraction, 0.8);
  const Scenario on = ParseScenario(
      Edit("{alpha_m: 1.0}", "{alpha_m: 1.0, centre_escape_gain: 2, centre_escape_radius: 0.6}"),
      "ok.yaml");
  EXPECT_EQ(on.navigation.centre_escape.gain, 2.0);
  EXPECT_EQ(on.navigation.centre_escape.radius_fraction, 0.6);
}

TEST(ScenarioFile, LargestRobotIdIsAcceptedByLoaderAndReceivers) {
  // The loader's bound is the one the receivers check (kMaxRobotId).
  const Scenario s =
      ParseScenario(Edit("{id: 2,", "{id: " + std::to_string(kMaxRobotId) + ","), "ok.yaml");
  EXPECT_EQ(s.robots.back().id, kMaxRobotId);
}

TEST(ScenarioFile, MissingFileIsAClearError) {
  try {
    LoadScenario("/nonexistent/x.yaml");
    FAIL() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.yaml: cannot open"), std::string::npos);
  }
}

/// The lines of a message (one error each).
std::vector<std::string> Lines(const std::string& message) {
  std::vector<std::string> lines;
  std::istringstream in(message);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(ScenarioFile, MisspeltRequiredKeyIsUnknownWithTheValidKeyNotMissing) {
  const std::string message = ErrorOf(Edit("centre_m: [5, 5]", "center_m: [5, 5]"));
  EXPECT_NE(message.find("bad.yaml:7:28: obstacles[0].center_m: unknown key center_m (did you "
                         "mean centre_m?)"),
            std::string::npos)
      << message;
  // The misspelling explains the missing key: reported once, not twice.
  EXPECT_EQ(message.find("missing"), std::string::npos) << message;
  EXPECT_EQ(Lines(message).size(), 1u) << message;
}

TEST(ScenarioFile, MisspeltKeyInsideALawSection) {
  const std::string message =
      ErrorOf(Edit("  position_m: [0, 0]\n",
                   "  position_m: [0, 0]\n  law: {kind: waypoints, waypoint_m: [[1, 1]]}\n"));
  EXPECT_NE(message.find(":6:"), std::string::npos) << message;
  EXPECT_NE(message.find("centre.law.waypoint_m: unknown key waypoint_m (did you mean "
                         "waypoints_m?)"),
            std::string::npos)
      << message;
  EXPECT_EQ(message.find("needs at least one waypoint"), std::string::npos) << message;
  // Without any waypoints key the law's own requirement is reported.
  const std::string none =
      ErrorOf(Edit("  position_m: [0, 0]\n", "  position_m: [0, 0]\n  law: {kind: waypoints}\n"));
  EXPECT_NE(none.find("centre.law.waypoints_m: the waypoints law needs at least one waypoint"),
            std::string::npos)
      << none;
}

TEST(ScenarioFile, MisspeltEnumValueNamesTheClosestChoice) {
  const std::string message = ErrorOf(Edit("shape: circle", "shape: circel"));
  EXPECT_NE(message.find("obstacles[0].shape: expected one of rectangle, circle, got circel (did "
                         "you mean circle?)"),
            std::string::npos)
      << message;
}

TEST(ScenarioFile, UnrelatedUnknownKeyGetsNoSuggestion) {
  const std::string message = ErrorOf(Edit("duration_s: 2.0", "duration_s: 2.0\nwheels: 4"));
  EXPECT_NE(message.find("bad.yaml:3:1: wheels: unknown key wheels"), std::string::npos) << message;
  EXPECT_EQ(message.find("did you mean"), std::string::npos) << message;
}

TEST(ScenarioFile, EveryErrorOfAFileAtOnceInFileOrder) {
  // Four independent errors in four sections: each on its own line with
  // its own FILE:LINE:COL, in the order of the file.
  std::string text = Edit("{alpha_m: 1.0}", "{alpha_m: -1.0}");
  text.replace(text.find("duration_s: 2.0"), 15, "duration_s: long");
  text.replace(text.find("shape: circle"), 13, "shape: hexagon");
  text.replace(text.find("{id: 2, position_m"), 18, "{id: 2, positon_m");
  const std::vector<std::string> lines = Lines(ErrorOf(text));
  ASSERT_EQ(lines.size(), 4u) << ErrorOf(text);
  EXPECT_EQ(lines[0].rfind("bad.yaml:2:13: duration_s: expected a number", 0), 0u) << lines[0];
  EXPECT_EQ(lines[1].rfind("bad.yaml:3:22: formation.alpha_m: out of range", 0), 0u) << lines[1];
  EXPECT_EQ(lines[2].rfind("bad.yaml:7:20: obstacles[0].shape: expected one of", 0), 0u)
      << lines[2];
  EXPECT_EQ(lines[3].rfind("bad.yaml:10:13: robots[1].positon_m: unknown key positon_m (did you "
                           "mean position_m?)",
                           0),
            0u)
      << lines[3];
}

TEST(ScenarioFile, ErrorsAreBoundedWithACountOfTheRest) {
  std::string extra;
  const size_t n = kMaxScenarioErrors + 7;
  for (size_t i = 0; i < n; ++i) extra += "zz_unknown_" + std::to_string(i) + ": 1\n";
  const std::vector<std::string> lines = Lines(ErrorOf(std::string(kValid) + extra));
  ASSERT_EQ(lines.size(), kMaxScenarioErrors + 1);
  for (size_t i = 0; i < kMaxScenarioErrors; ++i) {
    EXPECT_EQ(lines[i].rfind("bad.yaml:" + std::to_string(11 + i) + ":1: zz_unknown_", 0), 0u)
        << lines[i];
  }
  EXPECT_EQ(lines.back(), "(7 more errors not shown)");
}

TEST(ScenarioFile, RobotAndObstacleIdsCountFromOneByDefault) {
  const std::string text = R"(duration_s: 2.0
obstacles:
  - {shape: circle, centre_m: [5, 5], radius_m: 1.0}
  - {shape: circle, centre_m: [-5, 5], radius_m: 1.0}
robots:
  - {position_m: [0, 2]}
  - {position_m: [1, 2]}
)";
  const Scenario s = ParseScenario(text, "ids.yaml");
  ASSERT_EQ(s.navigation.obstacles.size(), 2u) << text;
  EXPECT_EQ(s.navigation.obstacles[0].id, 1);
  EXPECT_EQ(s.navigation.obstacles[1].id, 2);
  ASSERT_EQ(s.robots.size(), 2u);
  EXPECT_EQ(s.robots[0].id, 1);
  EXPECT_EQ(s.robots[1].id, 2);
}

/// A directory of scenario files for one test, removed at the end.
class ExtendsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("formation_extends_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_ / "sub");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) const {
    const std::filesystem::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  std::string ErrorOfFile(const std::string& path) const {
    try {
      LoadScenario(path);
    } catch (const ScenarioError& e) {
      return e.what();
    }
    return "";
  }
  std::filesystem::path dir_;
};

TEST_F(ExtendsTest, MapsMergeKeyByKeyListsAndScalarsReplace) {
  Write("base.yaml", std::string(kValid) + "description: the base\n");
  const std::string child = Write("sub/child.yaml",
                                  "extends: ../base.yaml\n"
                                  "duration_s: 3.0\n"
                                  "formation: {k_sk: 7}\n"
                                  "robots:\n"
                                  "  - {id: 4, position_m: [0, 3]}\n"
                                  "  - {id: 5, position_m: [2, 3]}\n"
                                  "  - {id: 6, position_m: [4, 3]}\n");
  const Scenario base = LoadScenario((dir_ / "base.yaml").string());
  const Scenario s = LoadScenario(child);
  EXPECT_EQ(s.duration_s, 3.0);                    // scalar replaced
  EXPECT_EQ(s.navigation.formation.k_sk, 7.0);     // map merged: new key
  EXPECT_EQ(s.navigation.formation.alpha_m, 1.0);  // map merged: base's key kept
  EXPECT_EQ(s.navigation.formation.k_r, base.navigation.formation.k_r);
  ASSERT_EQ(s.robots.size(), 3u);  // list replaced
  EXPECT_EQ(s.robots[0].id, 4);
  EXPECT_EQ(s.navigation.obstacles.size(), base.navigation.obstacles.size());  // inherited
  EXPECT_EQ(s.name, "child");  // name and description are the file's own
  EXPECT_EQ(s.description, "");
  // The merged text is a scenario of its own with the same values.
  const Scenario again = ParseScenario(MergedScenarioText(child), child);
  EXPECT_EQ(again.duration_s, s.duration_s);
  EXPECT_EQ(again.navigation.formation.k_sk, s.navigation.formation.k_sk);
  EXPECT_EQ(again.robots.size(), s.robots.size());
  EXPECT_EQ(again.robots[2].position_m, s.robots[2].position_m);
  EXPECT_EQ(MergedScenarioText(child).find("extends"), std::string::npos);
}

TEST_F(ExtendsTest, ChainsAreFollowed) {
  Write("a.yaml", kValid);
  Write("b.yaml", "extends: a.yaml\nduration_s: 4.0\n");
  const std::string c = Write("c.yaml", "extends: b.yaml\nformation: {alpha_m: 2.0}\n");
  const Scenario s = LoadScenario(c);
  EXPECT_EQ(s.duration_s, 4.0);
  EXPECT_EQ(s.navigation.formation.alpha_m, 2.0);
  EXPECT_EQ(s.robots.size(), 2u);
}

TEST_F(ExtendsTest, ErrorsNameTheFileTheKeyCameFrom) {
  Write("base.yaml", Edit("{alpha_m: 1.0}", "{alpha_m: 1.0, kk: 3}"));
  const std::string child = Write("child.yaml", "extends: base.yaml\n\nduration_s: -1\n");
  const std::vector<std::string> lines = Lines(ErrorOfFile(child));
  ASSERT_EQ(lines.size(), 2u) << ErrorOfFile(child);
  EXPECT_EQ(lines[0].rfind(child + ":3:13: duration_s: out of range", 0), 0u) << lines[0];
  EXPECT_EQ(
      lines[1].rfind((dir_ / "base.yaml").string() + ":3:27: formation.kk: unknown key kk", 0), 0u)
      << lines[1];
}

TEST_F(ExtendsTest, CyclesAndMissingFilesAreRefused) {
  const std::string a = Write("a.yaml", "extends: b.yaml\n");
  Write("b.yaml", "extends: a.yaml\n");
  const std::string cycle = ErrorOfFile(a);
  EXPECT_NE(cycle.find("extends: a cycle: "), std::string::npos) << cycle;
  EXPECT_NE(cycle.find("b.yaml:1:10:"), std::string::npos) << cycle;
  const std::string self = Write("self.yaml", "extends: self.yaml\n");
  EXPECT_NE(ErrorOfFile(self).find("a cycle"), std::string::npos) << ErrorOfFile(self);
  const std::string missing = Write("m.yaml", "extends: nowhere.yaml\n");
  EXPECT_NE(ErrorOfFile(missing).find("m.yaml:1:10: extends: cannot open scenario file"),
            std::string::npos)
      << ErrorOfFile(missing);
  const std::string bad = Write("n.yaml", "extends: [x]\n");
  EXPECT_NE(ErrorOfFile(bad).find("extends: expected the path of a scenario file"),
            std::string::npos);
}

}  // namespace
}  // namespace formation::io
