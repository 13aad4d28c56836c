// Scenario files: every paper scenario loads; every kind of bad input is
// rejected with a message naming the file, the line and the key.
#include <gtest/gtest.h>

#include <filesystem>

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

}  // namespace
}  // namespace formation::io
