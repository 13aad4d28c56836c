// A diverged run fails loudly: a recorded state that is not finite or
// beyond kMaxStateMagnitude stops the run with an error naming the robot,
// the step and the quantity; the run directory is marked failed and holds
// only finite samples.
#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "formation/team.hpp"
#include "formation_io/run_recorder.hpp"
#include "formation_io/scenario_file.hpp"
#include "test_support.hpp"

namespace formation {
namespace {

io::TrajectoryRow Row(int id, double t) {
  io::TrajectoryRow r;
  r.robot_id = id;
  r.time_s = t;
  r.nav_p_m = Vec2(1.0, 2.0);
  r.has_robot = true;
  r.x_m = 1.0;
  return r;
}

TEST(Divergence, FindsTheFirstBadQuantityAndNamesIt) {
  std::vector<io::TrajectoryRow> rows{Row(1, 0.5), Row(3, 0.5)};
  EXPECT_EQ(io::FindDivergence(50, rows), "");
  rows[1].nav_v_mps.x() = std::numeric_limits<double>::quiet_NaN();
  const std::string nan = io::FindDivergence(50, rows);
  EXPECT_NE(nan.find("robot 3"), std::string::npos) << nan;
  EXPECT_NE(nan.find("step 50"), std::string::npos) << nan;
  EXPECT_NE(nan.find("nav_vx_mps"), std::string::npos) << nan;
  EXPECT_NE(nan.find("not finite"), std::string::npos) << nan;
  // Finite but beyond the bound, on a robot column; the first robot wins.
  rows[0].tau_left_Nm = 2.0 * io::kMaxStateMagnitude;
  const std::string big = io::FindDivergence(50, rows);
  EXPECT_NE(big.find("robot 1"), std::string::npos) << big;
  EXPECT_NE(big.find("tau_left_Nm"), std::string::npos) << big;
  EXPECT_NE(big.find("beyond"), std::string::npos) << big;
  // At the bound is still a state; infinity is not; robot columns of a
  // navigation row are not looked at.
  rows[0].tau_left_Nm = -io::kMaxStateMagnitude;
  rows[1].nav_v_mps.x() = 0.0;
  EXPECT_EQ(io::FindDivergence(50, rows), "");
  rows[0].theta_rad = std::numeric_limits<double>::infinity();
  EXPECT_NE(io::FindDivergence(50, rows).find("theta_rad"), std::string::npos);
  rows[0].has_robot = false;
  EXPECT_EQ(io::FindDivergence(50, rows), "");
}

// integrated_alpha3_obstacle without the agent speed limit: the rotating
// field (k_OA = 27) accelerates agents to hundreds of m/s and the
// navigation state stops being finite (about 65 s into the run). The run
// loop of formation_sim must stop there, not write NaN rows and end
// "complete".
TEST(Divergence, DivergedIntegratedRunIsMarkedFailedWithOnlyFiniteRows) {
  const std::string path = test::SourcePath("scenarios/integrated_alpha3_obstacle.yaml");
  Scenario s = io::LoadScenario(path);
  s.navigation.agent.max_speed_mps = 0.0;
  s.duration_s = 90.0;
  const std::filesystem::path out = std::filesystem::temp_directory_path() /
                                    ("formation_test_divergence_" + std::to_string(::getpid()));
  std::filesystem::remove_all(out);
  std::string error;
  long long failed_step = -1;
  {
    io::RunRecorder recorder(s, path, out);
    const OnboardModel onboard = s.Onboard();
    RobotTeamState state = MakeRobotTeamState(s);
    std::vector<TeamEvent> events;
    std::vector<MemberSample> samples;
    try {
      while (state.step < s.StepCount()) {
        const long long step = state.step;
        StepRobotTeam(s, onboard, state, events, samples);
        recorder.RecordEvents(events);
        failed_step = step;
        recorder.RecordRobotSample(step, samples);
      }
      recorder.Finish("");
    } catch (const io::DivergedRunError& e) {
      error = e.what();
      recorder.Fail(error);
    }
  }
  ASSERT_FALSE(error.empty()) << "the run did not diverge: the test means nothing";
  EXPECT_NE(error.find("robot "), std::string::npos) << error;
  EXPECT_NE(error.find("step " + std::to_string(failed_step)), std::string::npos) << error;
  EXPECT_LT(failed_step, s.StepCount() - 1);
  std::ifstream status_in(out / "status.json");
  const nlohmann::json status = nlohmann::json::parse(status_in);
  EXPECT_EQ(status["status"], "failed");
  EXPECT_EQ(status["reason"], error);
  EXPECT_FALSE(std::filesystem::exists(out / "metrics.json"));
  // Every row written is finite, and they end before the diverged sample.
  std::ifstream traj(out / "trajectory.csv");
  std::string line;
  std::getline(traj, line);  // header
  long long rows = 0;
  double last_t = -1.0;
  while (std::getline(traj, line)) {
    ++rows;
    std::string lower = line;
    for (char& c : lower) c = static_cast<char>(std::tolower(c));
    EXPECT_EQ(lower.find("nan"), std::string::npos) << line;
    EXPECT_EQ(lower.find("inf"), std::string::npos) << line;
    last_t = std::stod(line.substr(0, line.find(',')));
  }
  EXPECT_GT(rows, 0);
  EXPECT_LT(last_t, failed_step * s.navigation.sample_time_s - 1e-9);
  std::filesystem::remove_all(out);
}

}  // namespace
}  // namespace formation
