#include "recording_player.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "bridge_channels.hpp"
#include "codec.hpp"
#include "formation_io/scenario_file.hpp"
#include "formation_transport/topics.hpp"
#include "foxglove_server.hpp"
#include "recording.hpp"
#include "run_control_service.hpp"
#include "scene_view.hpp"
#include "schema.hpp"

namespace formation::spy {
namespace {
namespace tp = formation::transport;
namespace runtime = formation::runtime;
using Clock = std::chrono::steady_clock;
constexpr const char* kPlaying = "playback.playing";
constexpr const char* kSpeed = "playback.speed";
constexpr const char* kTime = "playback.time_s";
constexpr const char* kStart = "playback.start_s";
constexpr const char* kEnd = "playback.end_s";
constexpr double kMinSpeed = 0.01, kMaxSpeed = 1000.0;

// One event of the recording on the sim-time axis.
struct Event {
  double time_s = 0;
  int kind = 0;           ///< 0 tick, 1 output, 2 output gone
  std::size_t index = 0;  ///< into ticks / outputs; robot id for kind 2
};

// The recording, decoded once, in sim-time order.
struct Timeline {
  std::vector<Owned<formation_msgs_WorldTick>> ticks;
  std::vector<Owned<formation_msgs_RobotOutput>> outputs;
  std::optional<Owned<formation_msgs_ObstacleSet>> obstacles;
  std::optional<Owned<formation_msgs_Mission>> mission;
  std::vector<Event> events;
  double start_s = 0, end_s = 0;
};

Timeline Load(const std::string& path) {
  RecordingReader reader(path);
  Timeline tl;
  const auto& tick_records = reader.Samples(std::string(tp::kWorldTickTopic));
  const auto& output_records = reader.Samples(std::string(tp::kRobotOutputTopic));
  tl.ticks.reserve(tick_records.size());  // no reallocation: the samples point into their vectors
  tl.outputs.reserve(output_records.size());
  std::vector<std::pair<double, double>> received;  // (reception t_s, sim time) of the ticks
  auto fail = [&](const std::string& topic, const std::exception& e) {
    throw SpyError(kFailure, path + ": " + topic + ": " + e.what());
  };
  for (const RecordedSample& r : tick_records) {
    if (!r.valid) continue;
    tl.ticks.emplace_back();
    try {
      FromJson(r.data, tl.ticks.back());
    } catch (const std::exception& e) {
      fail(std::string(tp::kWorldTickTopic), e);
    }
    const double t = tl.ticks.back().sample.time_s;
    tl.events.push_back({t, 0, tl.ticks.size() - 1});
    received.emplace_back(r.t_s, t);
  }
  if (tl.ticks.empty())
    throw SpyError(kFailure, path + ": no world_tick recorded: nothing to play");
  for (const RecordedSample& r : output_records) {
    if (!r.valid) {
      // A state change has a reception time only: it happened after the
      // last tick received before it.
      const int id = r.data.value("robot_id", -1);
      auto it = std::upper_bound(received.begin(), received.end(), std::make_pair(r.t_s, 1e300));
      const double t = it == received.begin() ? 0.0 : std::prev(it)->second;
      if (id >= 0) tl.events.push_back({t, 2, static_cast<std::size_t>(id)});
      continue;
    }
    tl.outputs.emplace_back();
    try {
      FromJson(r.data, tl.outputs.back());
    } catch (const std::exception& e) {
      fail(std::string(tp::kRobotOutputTopic), e);
    }
    tl.events.push_back({tl.outputs.back().sample.time_s, 1, tl.outputs.size() - 1});
  }
  for (const RecordedSample& r : reader.Samples(std::string(tp::kObstaclesTopic))) {
    if (!r.valid) continue;
    tl.obstacles.emplace();
    try {
      FromJson(r.data, *tl.obstacles);
    } catch (const std::exception& e) {
      fail(std::string(tp::kObstaclesTopic), e);
    }
  }
  for (const RecordedSample& r : reader.Samples(std::string(tp::kMissionTopic))) {
    if (!r.valid) continue;
    tl.mission.emplace();
    try {
      FromJson(r.data, *tl.mission);
    } catch (const std::exception& e) {
      fail(std::string(tp::kMissionTopic), e);
    }
  }
  // Sim-time order; at the same time a tick before the outputs answering it.
  std::stable_sort(tl.events.begin(), tl.events.end(), [](const Event& a, const Event& b) {
    return a.time_s != b.time_s ? a.time_s < b.time_s : a.kind < b.kind;
  });
  tl.start_s = tl.ticks.front().sample.time_s;
  tl.end_s = tl.start_s;
  for (const auto& t : tl.ticks) tl.end_s = std::max(tl.end_s, t.sample.time_s);
  return tl;
}

}  // namespace

std::string ApplyPlaybackParameters(const std::string& body, PlaybackState& state) {
  const Json j = Json::parse(body, nullptr, false);
  if (!j.is_array()) return "setParameters: 'parameters' must be an array";
  PlaybackState next = state;
  for (const Json& p : j) {
    if (!p.is_object() || !p.contains("name") || !p["name"].is_string()) {
      return "setParameters: each parameter needs a string 'name'";
    }
    const std::string name = p["name"].get<std::string>();
    const Json value = p.value("value", Json());
    if (name == kPlaying) {
      if (!value.is_boolean()) return std::string(kPlaying) + ": must be true or false";
      next.playing = value.get<bool>();
    } else if (name == kSpeed) {
      if (!value.is_number() || !(value.get<double>() >= kMinSpeed) ||
          !(value.get<double>() <= kMaxSpeed)) {
        return std::string(kSpeed) + ": must be a number from 0.01 to 1000";
      }
      next.speed = value.get<double>();
    } else if (name == kTime) {
      if (!value.is_number() || !std::isfinite(value.get<double>())) {
        return std::string(kTime) + ": must be a finite number [s]";
      }
      next.time_s = std::clamp(value.get<double>(), state.start_s, state.end_s);
    } else if (name == kStart || name == kEnd) {
      return name + ": read only";
    } else {
      return "setParameters: unknown parameter '" + name.substr(0, 64) + "' (this server has " +
             kPlaying + ", " + kSpeed + ", " + kTime + ")";
    }
  }
  state = next;
  return "";
}

std::string PlaybackParameterValues(const PlaybackState& state, const std::string& names) {
  auto want = [&](const char* n) { return ParameterWanted(names, n); };
  Json out = Json::array();
  auto number = [&](const char* n, double v) {
    if (want(n)) out.push_back({{"name", n}, {"value", v}, {"type", "float64"}});
  };
  if (want(kPlaying)) out.push_back({{"name", kPlaying}, {"value", state.playing}});
  number(kSpeed, state.speed);
  number(kTime, state.time_s);
  number(kStart, state.start_s);
  number(kEnd, state.end_s);
  return out.dump();
}

int RunServeRecording(const ServeOptions& o, runtime::ShutdownSignals& signals) {
  scene::RunView fresh;
  if (!o.scenario.empty()) {
    try {
      const Scenario scenario = io::LoadScenario(o.scenario);
      fresh.charge_C = scenario.navigation.agent.charge_C;
      if (scenario.kind != ScenarioKind::kNavigation) {
        fresh.footprint_radius_m = scenario.FootprintRadius();
      }
    } catch (const std::exception& e) {
      throw SpyError(kUsage, std::string("--scenario: ") + e.what());
    }
  }
  const Timeline tl = Load(o.recording);

  foxglove::ServerParams params;
  params.bind = o.bind;
  params.port = o.port;
  params.max_clients = o.max_clients;
  params.client_queue_bytes = static_cast<std::size_t>(o.client_queue_kib) * 1024;
  params.stall_timeout_s = o.stall_timeout_s;
  params.name = "formation_spy serve (recording " + o.recording + ")";
  foxglove::Server server(params, PlaybackChannels(), foxglove::ViewerFiles());

  std::mutex mutex;  // guards requested (the I/O thread sets it)
  PlaybackState requested;
  requested.start_s = requested.time_s = tl.start_s;
  requested.end_s = tl.end_s;
  bool seek = true;  // requested.time_s is a seek not yet applied
  server.SetParameterHandler([&](const foxglove::ParameterRequest& request) {
    std::lock_guard lock(mutex);
    if (!request.set) {
      return foxglove::ParameterReply{PlaybackParameterValues(requested, request.body), ""};
    }
    if (!ControlAllowed(request.client_address, o.allow_remote_control)) {
      return foxglove::ParameterReply{
          "", "playback control refused: client " + request.client_address +
                  " is not on loopback (start formation_spy serve with --allow-remote-control "
                  "to accept it)"};
    }
    PlaybackState next = requested;
    if (std::string why = ApplyPlaybackParameters(request.body, next); !why.empty()) {
      return foxglove::ParameterReply{"", why};
    }
    seek = seek || next.time_s != requested.time_s;
    if (next.playing && next.time_s >= next.end_s) {  // play at the end: from the start
      next.time_s = next.start_s;
      seek = true;
    }
    requested = next;
    const std::string values = PlaybackParameterValues(requested, "");
    server.PublishParameters(values);
    return foxglove::ParameterReply{values, ""};
  });
  try {
    server.Start();
  } catch (const std::exception& e) {
    throw SpyError(kFailure, e.what());
  }
  std::string host = (o.bind == "0.0.0.0" || o.bind == "::") ? "127.0.0.1" : o.bind;
  if (host.find(':') != std::string::npos) host = "[" + host + "]";
  if (!o.quiet) {
    std::fprintf(stderr,
                 "formation_spy serve: recording %s (%zu ticks, %.3f to %.3f s); open "
                 "http://%s:%d/ (Foxglove/Lichtblick: ws://%s:%d)\n",
                 o.recording.c_str(), tl.ticks.size(), tl.start_s, tl.end_s, host.c_str(),
                 server.port(), host.c_str(), server.port());
  }

  scene::RunView view;
  std::size_t cursor = 0;  // tl.events before it are applied to view
  auto publish = [&](int channel, long long key, std::uint64_t t_ns, const Json& j) {
    server.Publish(channel, key, t_ns, j.dump());
  };
  auto reset = [&] {
    view = fresh;
    view.world = "running";
    cursor = 0;
    if (tl.obstacles) {
      scene::ApplyObstacles(view, tl.obstacles->sample);
      publish(kChObstacles, 0, 0, ToJson(tl.obstacles->sample));
    }
    if (tl.mission) {
      scene::ApplyMission(view, tl.mission->sample);
      publish(kChMission, 0, 0, ToJson(tl.mission->sample));
    }
  };
  // Applies every event up to `t_s`; publishes the project topics' latest.
  auto advance_to = [&](double t_s) {
    bool moved = false;
    const formation_msgs_WorldTick* last_tick = nullptr;
    std::map<int, const formation_msgs_RobotOutput*> last_outputs;
    while (cursor < tl.events.size() && tl.events[cursor].time_s <= t_s) {
      const Event& e = tl.events[cursor++];
      moved = true;
      if (e.kind == 0) {
        scene::ApplyTick(view, tl.ticks[e.index].sample);
        scene::ExtendCentrePath(view, 0.05, 4000);
        last_tick = &tl.ticks[e.index].sample;
      } else if (e.kind == 1) {
        const formation_msgs_RobotOutput& out = tl.outputs[e.index].sample;
        scene::ApplyOutput(view, out);
        last_outputs[out.robot_id] = &out;
      } else {
        scene::OutputGone(view, static_cast<int>(e.index));
      }
    }
    if (last_tick) {
      server.SetTime(SimNs(last_tick->time_s));
      if (server.HasSubscribers(kChWorldTick))
        publish(kChWorldTick, 0, SimNs(last_tick->time_s), ToJson(*last_tick));
    }
    if (server.HasSubscribers(kChRobotOutput)) {
      for (const auto& [id, out] : last_outputs)
        publish(kChRobotOutput, id, SimNs(out->time_s), ToJson(*out));
    }
    return moved;
  };

  const auto scene_period = Seconds(1.0 / o.scene_rate_hz);
  const Clock::time_point start = Clock::now();
  const Clock::time_point until =
      o.duration_s > 0 ? start + Seconds(o.duration_s) : Clock::time_point::max();
  Clock::time_point last = start, next_scene = start, next_broadcast = start;
  PlaybackState shown = requested;
  bool dirty = true;
  std::string stopped_by = "signal";
  for (;;) {
    const Clock::time_point now = Clock::now();
    const double wall_dt = std::chrono::duration<double>(now - last).count();
    last = now;
    bool ended = false;
    {
      std::lock_guard lock(mutex);
      if (seek) {
        seek = false;
        if (requested.time_s < shown.time_s || cursor == 0) reset();
      } else if (requested.playing) {
        requested.time_s = std::min(requested.end_s, requested.time_s + requested.speed * wall_dt);
        if (requested.time_s >= requested.end_s) {
          requested.playing = false;
          ended = true;
        }
      }
      shown = requested;
    }
    dirty |= advance_to(shown.time_s);
    if (ended || (shown.playing && now >= next_broadcast)) {
      next_broadcast = now + std::chrono::milliseconds(250);
      server.PublishParameters(PlaybackParameterValues(shown, ""));
    }
    if (now >= next_scene && dirty) {
      next_scene = now + scene_period;
      dirty = false;
      const std::uint64_t t = SimNs(view.time_s);
      publish(kChViewState, 0, t, scene::ViewStateJson(view));
      publish(kChCentrePath, 0, t, scene::CentrePathJson(view));
      publish(kChSceneObstacles, 0, t, scene::ObstaclesScene(view));
      if (server.HasSubscribers(kChSceneRobots))
        publish(kChSceneRobots, 0, t, scene::RobotsScene(view));
      if (server.HasSubscribers(kChSceneAgents))
        publish(kChSceneAgents, 0, t, scene::AgentsScene(view));
      if (server.HasSubscribers(kChSceneFormation))
        publish(kChSceneFormation, 0, t, scene::FormationScene(view));
      if (server.HasSubscribers(kChTf)) publish(kChTf, 0, t, scene::Transforms(view));
    }
    if (signals.Requested()) break;
    if (now >= until) {
      stopped_by = "duration";
      break;
    }
    if (o.until_done && ended) {
      stopped_by = "end of the recording";
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  server.Stop();
  if (!o.quiet) {
    const foxglove::ServerStats st = server.Stats();
    std::fprintf(stderr,
                 "formation_spy serve: stopped (%s): %lld clients (%lld refused), %lld messages "
                 "sent, %lld bad client messages\n",
                 stopped_by.c_str(), st.clients_total, st.clients_refused, st.messages_sent,
                 st.bad_client_msgs);
  }
  return kOk;
}

}  // namespace formation::spy
