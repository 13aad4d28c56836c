#include "mcap_scene.hpp"

#include <cmath>

#include "codec.hpp"
#include "formation_io/scenario_file.hpp"
#include "formation_transport/topics.hpp"
#include "mcap_writer.hpp"

namespace formation::spy {
namespace tp = formation::transport;

SceneChannelParams SceneParamsFromScenario(const std::string& scenario_path, double rate_hz) {
  SceneChannelParams p;
  p.rate_hz = rate_hz;
  if (scenario_path.empty()) return p;
  try {
    const Scenario s = io::LoadScenario(scenario_path);
    p.charge_C = s.navigation.agent.charge_C;
    if (s.kind != ScenarioKind::kNavigation) p.footprint_radius_m = s.FootprintRadius();
  } catch (const std::exception& e) {
    throw SpyError(kUsage, std::string("--scenario: ") + e.what());
  }
  return p;
}

McapScene::McapScene(mcap::Writer& writer, const SceneChannelParams& params)
    : writer_(writer), params_(params) {
  view_.charge_C = params.charge_C;
  view_.footprint_radius_m = params.footprint_radius_m;
  view_.world = "running";
  const std::uint16_t scene =
      writer_.AddSchema("foxglove.SceneUpdate", "jsonschema", scene::SceneUpdateSchema());
  const std::uint16_t tf =
      writer_.AddSchema("foxglove.FrameTransforms", "jsonschema", scene::FrameTransformsSchema());
  robots_ = writer_.AddChannel(scene, "scene/robots", "json");
  agents_ = writer_.AddChannel(scene, "scene/agents", "json");
  formation_ = writer_.AddChannel(scene, "scene/formation", "json");
  obstacles_ = writer_.AddChannel(scene, "scene/obstacles", "json");
  tf_ = writer_.AddChannel(tf, "tf", "json");
}

void McapScene::Add(const std::string& topic, const RecordedSample& s, std::uint64_t log_ns) {
  if (topic == tp::kRobotOutputTopic) {
    if (!s.valid) {
      if (s.data.contains("robot_id") && s.data["robot_id"].is_number_integer())
        scene::OutputGone(view_, s.data["robot_id"].get<int>());
      return;
    }
    Owned<formation_msgs_RobotOutput> o;
    FromJson(s.data, o);
    scene::ApplyOutput(view_, o.sample);
  } else if (topic == tp::kObstaclesTopic && s.valid) {
    Owned<formation_msgs_ObstacleSet> o;
    FromJson(s.data, o);
    scene::ApplyObstacles(view_, o.sample);
  } else if (topic == tp::kMissionTopic && s.valid) {
    Owned<formation_msgs_Mission> m;
    FromJson(s.data, m);
    scene::ApplyMission(view_, m.sample);
  } else if (topic == tp::kWorldTickTopic && s.valid) {
    Owned<formation_msgs_WorldTick> t;
    FromJson(s.data, t);
    scene::ApplyTick(view_, t.sample);
    scene::ExtendCentrePath(view_, 0.05, 4000);
    // 1e-9 s: a tick's k * dt may round just below a multiple of the period.
    if (!written_ || view_.time_s >= next_s_ - 1e-9) Write(log_ns);
  }
}

void McapScene::Write(std::uint64_t log_ns) {
  written_ = true;
  // The next multiple of the period: scenes on a fixed grid of sim time.
  next_s_ = (std::floor(view_.time_s * params_.rate_hz + 1e-6) + 1.0) / params_.rate_hz;
  const double t = view_.time_s;
  const std::uint64_t sim_ns =
      (std::isfinite(t) && t > 0) ? static_cast<std::uint64_t>(std::llround(t * 1e9)) : 0;
  auto put = [&](std::uint16_t channel, const Json& j) {
    writer_.WriteMessage(channel, sequence_++, log_ns, sim_ns, j.dump());
    ++messages_;
  };
  put(robots_, scene::RobotsScene(view_));
  put(agents_, scene::AgentsScene(view_));
  put(formation_, scene::FormationScene(view_));
  put(obstacles_, scene::ObstaclesScene(view_));
  put(tf_, scene::Transforms(view_));
}

}  // namespace formation::spy
