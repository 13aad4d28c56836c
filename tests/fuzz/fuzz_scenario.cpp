// Fuzz target "scenario": formation::io::ParseScenario on arbitrary bytes.
//
// Contract: ParseScenario either throws ScenarioError (FILE:LINE:COLUMN: KEY:
// problem; every program turns it into exit code 2) or returns a scenario
// that every process can run. Any other exception escapes (libFuzzer reports
// it), and for an accepted scenario the target checks what the processes
// derive from it before the first tick:
//   - the planner's mission, the world's obstacle set and first tick, and
//     every robot's first output pass the receivers' checks (Check*), else a
//     valid scenario would be rejected on the wire and the run would stall;
//   - they fit the IDL bounds (Cyclone serializes them and reads them back
//     to the same bits);
//   - a few samples of the simulator's own step (StepTeam / StepRobotTeam)
//     run without undefined behaviour (UBSan in the clang build).

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "formation/team.hpp"
#include "formation_io/scenario_file.hpp"
#include "formation_transport/convert.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace formation;
namespace tp = formation::transport;
using fuzz::Finding;

template <class T>
void CheckRoundTrip(const fuzz::CdrCodec& codec, const T& sample, const char* what) {
  const std::vector<std::uint8_t> wire = codec.Encode(&sample);
  if (wire.empty()) Finding(std::string("accepted scenario: Cyclone cannot serialize its ") + what);
  fuzz::Decoded<T> back(codec);
  if (!back.From(wire.data(), wire.size())) {
    Finding(std::string("accepted scenario: its ") + what + " does not deserialize");
  }
  if (codec.Encode(&*back) != wire)
    Finding(std::string("accepted scenario: its ") + what + " changes on the wire");
}

void CheckDerivedMessages(const Scenario& s) {
  static const fuzz::CdrCodec mission_codec(formation_msgs_Mission_desc);
  static const fuzz::CdrCodec obstacles_codec(formation_msgs_ObstacleSet_desc);
  static const fuzz::CdrCodec tick_codec(formation_msgs_WorldTick_desc);
  static const fuzz::CdrCodec output_codec(formation_msgs_RobotOutput_desc);

  if (s.StepCount() < 1) Finding("accepted scenario has no samples");

  std::vector<formation_msgs_Waypoint> waypoints;
  const formation_msgs_Mission mission = tp::MissionFromScenario(s, waypoints);
  if (const tp::ContentVerdict why = tp::CheckMission(mission); !why.ok()) {
    Finding("accepted scenario: robots reject its mission: " + std::string(why.reason));
  }
  CheckRoundTrip(mission_codec, mission, "mission");

  std::vector<formation_msgs_Obstacle> obstacles;
  const formation_msgs_ObstacleSet set = tp::ObstacleSetFromScenario(s, obstacles);
  if (const tp::ContentVerdict why = tp::CheckObstacleSet(set); !why.ok()) {
    Finding("accepted scenario: robots reject its obstacles: " + std::string(why.reason));
  }
  CheckRoundTrip(obstacles_codec, set, "obstacle set");

  std::vector<formation_msgs_RobotPose> poses;
  for (const RobotSpec& r : s.robots) {
    poses.push_back({r.id, true, r.position_m.x(), r.position_m.y(), r.heading_rad, 0.0, 0.0});
  }
  formation_msgs_WorldTick tick{};
  tick.step = 0;
  tick.time_s = 0.0;
  tick.robots._maximum = tick.robots._length = static_cast<std::uint32_t>(poses.size());
  tick.robots._buffer = poses.data();
  if (const tp::ContentVerdict why = tp::CheckWorldTick(tick); !why.ok()) {
    Finding("accepted scenario: robots reject its first tick: " + std::string(why.reason));
  }
  CheckRoundTrip(tick_codec, tick, "first world tick");

  const NavigationModel& model = s.navigation;
  for (const RobotSpec& r : s.robots) {
    // Barrier::RobotNodeName, which must fit Ready.node (string<64>).
    if (("robot_" + std::to_string(r.id)).size() > 64)
      Finding("accepted scenario: robot name too long for Ready");
    const AgentState agent = MakeAgentState(r.position_m);
    const formation_msgs_RobotOutput out =
        tp::MakeRobotOutput(r.id, 0, 0.0, agent, s.centre_initial, model, nullptr);
    if (const tp::ContentVerdict why = tp::CheckRobotOutput(out); !why.ok()) {
      Finding("accepted scenario: the world rejects robot " + std::to_string(r.id) +
              "'s output: " + std::string(why.reason));
    }
    CheckRoundTrip(output_codec, out, "robot output");
  }
}

// A few samples of the simulator's step, if the scenario is small enough to
// keep the target fast.
void StepALittle(const Scenario& s) {
  const double n = static_cast<double>(s.robots.size());
  const double work =
      n * n * s.navigation.substeps *
      (s.kind == ScenarioKind::kNavigation ? 1.0 : static_cast<double>(s.robot_substeps));
  if (work > 2e5) return;
  const long long samples = std::min<long long>(3, s.StepCount());
  std::vector<TeamEvent> events;
  if (s.kind == ScenarioKind::kNavigation) {
    TeamState state = MakeTeamState(s);
    for (long long k = 0; k < samples; ++k) StepTeam(s, state, events);
  } else {
    const OnboardModel onboard = s.Onboard();
    RobotTeamState state = MakeRobotTeamState(s);
    std::vector<MemberSample> member_samples;
    for (long long k = 0; k < samples; ++k)
      StepRobotTeam(s, onboard, state, events, member_samples);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  Scenario scenario;
  try {
    scenario = io::ParseScenario(text, "fuzz.yaml");
  } catch (const io::ScenarioError& e) {
    // The message must name the source, as "FILE:LINE:COLUMN: KEY: problem".
    if (std::strncmp(e.what(), "fuzz.yaml", 9) != 0)
      Finding(std::string("ScenarioError without the file name: ") + e.what());
    return 0;
  }  // anything else escaping is a finding (libFuzzer reports it; the runner aborts)
  CheckDerivedMessages(scenario);
  StepALittle(scenario);
  return 0;
}
