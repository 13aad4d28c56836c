#include "bridge_channels.hpp"

#include <cmath>
#include <string>
#include <string_view>

#include "formation.h"
#include "formation_transport/topics.hpp"
#include "run_history.hpp"
#include "scene_view.hpp"
#include "schema.hpp"

namespace formation::spy {
namespace tp = formation::transport;

std::vector<foxglove::ChannelSpec> BridgeChannels() {
  auto raw = [](std::string_view topic, const char* type) {
    return foxglove::ChannelSpec{std::string(topic), type, TopicJsonSchema(topic).dump()};
  };
  return {
      raw(tp::kWorldTickTopic, formation_msgs_WorldTick_desc.m_typename),
      raw(tp::kRobotOutputTopic, formation_msgs_RobotOutput_desc.m_typename),
      raw(tp::kObstaclesTopic, formation_msgs_ObstacleSet_desc.m_typename),
      raw(tp::kMissionTopic, formation_msgs_Mission_desc.m_typename),
      {"view/state", "formation_view.State", scene::ViewStateSchema()},
      {"view/centre_path", "formation_view.CentrePath", scene::CentrePathSchema()},
      {"scene/robots", "foxglove.SceneUpdate", scene::SceneUpdateSchema()},
      {"scene/agents", "foxglove.SceneUpdate", scene::SceneUpdateSchema()},
      {"scene/formation", "foxglove.SceneUpdate", scene::SceneUpdateSchema()},
      {"scene/obstacles", "foxglove.SceneUpdate", scene::SceneUpdateSchema()},
      {"tf", "foxglove.FrameTransforms", scene::FrameTransformsSchema()},
      {"view/history", "formation_view.History", scene::HistorySchema()},
  };
}

std::vector<foxglove::ChannelSpec> PlaybackChannels() {
  std::vector<foxglove::ChannelSpec> channels = BridgeChannels();
  channels.resize(kChTf + 1);
  return channels;
}

std::uint64_t SimNs(double t_s) {
  return (std::isfinite(t_s) && t_s > 0) ? static_cast<std::uint64_t>(std::llround(t_s * 1e9)) : 0;
}

}  // namespace formation::spy
