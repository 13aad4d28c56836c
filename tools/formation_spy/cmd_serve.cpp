// formation_spy serve: the run's topics and derived scene channels over the
// Foxglove WebSocket protocol, and the live page over HTTP, on one port
// (docs/viewer.md). A reader of the domain that writes one topic only:
// formation/run_control (pause, step, pace; run_control_service.hpp).
//
// Threads: this one (DDS: takes samples, keeps the latest state, encodes
// messages) and the server's I/O thread (clients). They meet only in
// foxglove::Server::Publish, which replaces the latest message of an
// instance and never waits for a client.
#include <arpa/inet.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <optional>
#include <set>

#include "bridge_channels.hpp"
#include "codec.hpp"
#include "commands.hpp"
#include "formation_dds/listener.hpp"
#include "formation_dds/reader.hpp"
#include "formation_dds/topic.hpp"
#include "formation_io/scenario_file.hpp"
#include "formation_transport/convert.hpp"
#include "formation_transport/hostile.hpp"
#include "formation_transport/qos.hpp"
#include "formation_transport/topics.hpp"
#include "foxglove_server.hpp"
#include "recording_player.hpp"
#include "run_control_service.hpp"
#include "run_history.hpp"
#include "scene_view.hpp"
#include "schema.hpp"

namespace formation::spy {
namespace tp = formation::transport;
namespace runtime = formation::runtime;
namespace dds = formation::dds;
using Clock = std::chrono::steady_clock;

void AddServeOptions(CLI::App& app, ServeOptions& o) {
  AddDdsOptions(app, o.dds);
  app.add_option("--port", o.port, "TCP port of the page and the WebSocket (default 8765; 0: any)")
      ->check(CLI::Range(0, 65535));
  app.add_option("--bind", o.bind,
                 "address to listen on (default 127.0.0.1: this host only; 0.0.0.0: every "
                 "interface, for a browser on another machine)")
      ->check(
          [](const std::string& address) -> std::string {
            in6_addr bytes{};  // large enough for either family
            if (inet_pton(AF_INET, address.c_str(), &bytes) == 1 ||
                inet_pton(AF_INET6, address.c_str(), &bytes) == 1)
              return "";
            return "not an IPv4 or IPv6 address: " + address;
          },
          "IP address");
  app.add_option("--scenario", o.scenario,
                 "the run's scenario file (optional): the agent charge q for r* (default 1 C), "
                 "the robot ids outputs are accepted from and the robots' footprint radius "
                 "(bodies and contacts drawn only with it)")
      ->check(CLI::ExistingFile);
  app.add_option("--scene-rate", o.scene_rate_hz,
                 "how often the derived channels (view/*, scene/*, tf) are rebuilt [Hz] "
                 "(default 20)")
      ->check(CLI::Range(0.5, 200.0));
  app.add_option("--max-clients", o.max_clients,
                 "WebSocket clients at once; more are refused with HTTP 503 (default 64)")
      ->check(CLI::Range(1, 1024));
  app.add_option("--client-queue-kib", o.client_queue_kib,
                 "per client: above this many KiB not yet written to its socket, the client is "
                 "skipped until it drains (default 1024)")
      ->check(CLI::Range(16, 65536));
  app.add_option("--stall-timeout", o.stall_timeout_s,
                 "a client skipped this long is disconnected [s] (default 5)")
      ->check(CLI::Range(0.1, 3600.0));
  app.add_flag("--reliable", o.reliable,
               "read world_tick/robot_output reliably (default best-effort: the bridge can never "
               "hold a writer back, and may miss samples, which the view does not need)");
  app.add_option("--duration", o.duration_s, "stop after this long [s] (default: until Ctrl-C)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--until-done", o.until_done,
               "stop once the world has finished (its world_tick writer was matched and is gone)");
  app.add_flag("-q,--quiet", o.quiet, "no start-up line and summary on stderr");
  app.add_flag("--allow-remote-control", o.allow_remote_control,
               "accept pause/step/pace (and playback control) from clients that are not on "
               "loopback (default: refused with an error status; the bridge has no "
               "authentication)");
  app.add_option("--recording", o.recording,
                 "serve this recording (a directory written by formation_spy record, or an MCAP "
                 "file) with play, pause, seek and speed instead of a live domain")
      ->check(CLI::ExistingPath);
}

namespace {

// The reader profile of each topic, with an infinite requested lease (it
// matches writers of any lease; theirs are still monitored).
template <class T>
dds::Qos TopicProfile() {
  return tp::TopicTraits<T>::DefaultQos();
}
template <class T>
dds::Qos ReaderProfile(bool reliable) {
  dds::Qos q;
  if constexpr (std::is_same_v<T, formation_msgs_WorldTick>) {
    q = tp::qos::WorldTickReader(dds::kInfinite);
  } else if constexpr (std::is_same_v<T, formation_msgs_RobotOutput>) {
    q = tp::qos::RobotOutputReader(dds::kInfinite);
  } else if constexpr (std::is_same_v<T, formation_msgs_ObstacleSet>) {
    q = tp::qos::ObstacleSetReader();
  } else {
    q = tp::qos::MissionReader();
  }
  dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC, DDS_INFINITY);
  if (!reliable && (std::is_same_v<T, formation_msgs_WorldTick> ||
                    std::is_same_v<T, formation_msgs_RobotOutput>)) {
    dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  }
  return q;
}

// One project topic: its own topic entity with the transport's receive-path
// check installed (invalid samples never enter the history and are
// counted), a reader and a read condition.
template <class T>
struct Source {
  Source(const dds::Participant& participant, tp::RejectionLog& log,
         typename tp::SampleFilter<T>::CheckFn check, bool reliable)
      : filter(std::string(tp::TopicTraits<T>::kName), log, std::move(check)),
        topic(tp::Filtered(tp::MakeTopic<T>(participant, TopicProfile<T>()), filter)),
        reader(participant, topic, ReaderProfile<T>(reliable), 64),
        condition(reader) {}
  tp::SampleFilter<T> filter;
  dds::Topic<T> topic;
  dds::Reader<T> reader;
  dds::ReadCondition condition;
};

}  // namespace

int RunServe(const ServeOptions& o, runtime::ShutdownSignals& signals) {
  if (!o.recording.empty()) return RunServeRecording(o, signals);
  scene::RunView view;
  std::optional<Scenario> scenario;
  if (!o.scenario.empty()) {
    try {
      scenario = io::LoadScenario(o.scenario);
    } catch (const std::exception& e) {
      throw SpyError(kUsage, std::string("--scenario: ") + e.what());
    }
    view.charge_C = scenario->navigation.agent.charge_C;
    // The robots' bodies, as the world measures their contacts (robot runs).
    if (scenario->kind != ScenarioKind::kNavigation) {
      view.footprint_radius_m = scenario->FootprintRadius();
    }
  }

  Session session(o.dds, signals);
  tp::RejectionLog rejections;
  auto output_check =
      scenario
          ? tp::RobotOutputCheck(*scenario)
          : std::function<tp::ContentVerdict(const formation_msgs_RobotOutput&)>(
                [](const formation_msgs_RobotOutput& out) { return tp::CheckRobotOutput(out); });
  Source<formation_msgs_WorldTick> ticks(
      session.participant(), rejections,
      [](const formation_msgs_WorldTick& t) { return tp::CheckWorldTick(t); }, o.reliable);
  Source<formation_msgs_RobotOutput> outputs(session.participant(), rejections, output_check,
                                             o.reliable);
  Source<formation_msgs_ObstacleSet> obstacles(session.participant(), rejections,
                                               &tp::CheckObstacleSet, true);
  Source<formation_msgs_Mission> missions(session.participant(), rejections, &tp::CheckMission,
                                          true);
  // robot_output writers that lost liveliness (a writer deleted while
  // alive is no loss: scene::WriterLost).
  dds::LapsedWriters lapsed(4096, dds::LapsedWriters::Count::kLapsed);
  const dds::DataListener liveliness(outputs.reader.Handle(), {}, lapsed.Recorder());
  session.waitset().Attach(ticks.condition, 1);
  session.waitset().Attach(outputs.condition, 2);
  session.waitset().Attach(obstacles.condition, 3);
  session.waitset().Attach(missions.condition, 4);

  foxglove::ServerParams params;
  params.bind = o.bind;
  params.port = o.port;
  params.max_clients = o.max_clients;
  params.client_queue_bytes = static_cast<std::size_t>(o.client_queue_kib) * 1024;
  params.stall_timeout_s = o.stall_timeout_s;
  params.name = "formation_spy serve (domain " + std::to_string(o.dds.domain) + ")";
  foxglove::Server server(params, BridgeChannels(), foxglove::ViewerFiles());
  // Run control (run_control_service.hpp). Without it (e.g. a secure
  // domain whose permissions do not let this participant write
  // formation/run_control) the bridge still shows the run.
  std::optional<RunControlService> control;
  std::string no_control;
  try {
    control.emplace(session.participant(), o.allow_remote_control);
  } catch (const std::exception& e) {
    no_control = std::string("run control unavailable: ") + e.what();
    std::fprintf(stderr, "formation_spy serve: %s\n", no_control.c_str());
  }
  server.SetParameterHandler([&](const foxglove::ParameterRequest& request) {
    if (!control) return foxglove::ParameterReply{"", no_control};
    foxglove::ParameterReply reply = control->Handle(request);
    if (request.set && reply.error.empty()) server.PublishParameters(reply.values);
    return reply;
  });
  try {
    server.Start();
  } catch (const std::exception& e) {
    throw SpyError(kFailure, e.what());
  }
  // The address a browser on this host opens (IPv6 literals in brackets).
  std::string host = (o.bind == "0.0.0.0" || o.bind == "::") ? "127.0.0.1" : o.bind;
  if (host.find(':') != std::string::npos) host = "[" + host + "]";
  if (!o.quiet) {
    std::fprintf(stderr,
                 "formation_spy serve: domain %d; open http://%s:%d/ (Foxglove/Lichtblick: "
                 "ws://%s:%d)\n",
                 o.dds.domain, host.c_str(), server.port(), host.c_str(), server.port());
  }

  // The run so far, for viewers that join late (view/history).
  scene::RunHistory history;
  std::map<dds_instance_handle_t, int> writer_robot;  // robot_output writer -> robot id
  auto publish = [&](int channel, long long key, std::uint64_t t_ns, const Json& j) {
    server.Publish(channel, key, t_ns, j.dump());
  };
  bool dirty = false;  // the view changed since the derived channels were built
  auto drain = [&] {
    dirty |=
        ticks.reader.Take([&](const formation_msgs_WorldTick& s, const dds_sample_info_t& info) {
          if (!info.valid_data) return;
          scene::ApplyTick(view, s);
          history.Add(view);  // every tick, as far as its spacing lets it
          server.SetTime(SimNs(s.time_s));
          if (server.HasSubscribers(kChWorldTick))
            publish(kChWorldTick, 0, SimNs(s.time_s), ToJson(s));
        });
    dirty |= outputs.reader.Take(
        [&](const formation_msgs_RobotOutput& s, const dds_sample_info_t& info) {
          if (!info.valid_data) {
            scene::OutputGone(view, s.robot_id);
            return;
          }
          scene::ApplyOutput(view, s);
          if (writer_robot.size() < 4096) writer_robot[info.publication_handle] = s.robot_id;
          if (server.HasSubscribers(kChRobotOutput))
            publish(kChRobotOutput, s.robot_id, SimNs(s.time_s), ToJson(s));
        });
    dirty |= obstacles.reader.Take(
        [&](const formation_msgs_ObstacleSet& s, const dds_sample_info_t& info) {
          if (!info.valid_data) return;
          scene::ApplyObstacles(view, s);
          // Transient local: kept, and sent to every subscriber that comes later.
          publish(kChObstacles, 0, SimNs(view.time_s), ToJson(s));
          publish(kChSceneObstacles, 0, SimNs(view.time_s), scene::ObstaclesScene(view));
        });
    dirty |=
        missions.reader.Take([&](const formation_msgs_Mission& s, const dds_sample_info_t& info) {
          if (!info.valid_data) return;
          scene::ApplyMission(view, s);
          publish(kChMission, 0, SimNs(view.time_s), ToJson(s));
        });
    for (dds_instance_handle_t h : lapsed.Take()) {
      auto it = writer_robot.find(h);
      if (it != writer_robot.end()) scene::WriterLost(view, it->second);
    }
  };

  const auto scene_period = Seconds(1.0 / o.scene_rate_hz);
  const Clock::time_point start = Clock::now();
  const Clock::time_point until =
      o.duration_s > 0 ? start + Seconds(o.duration_s) : Clock::time_point::max();
  Clock::time_point next_scene = start;
  Clock::time_point next_path = start;
  Clock::time_point next_history = start;
  std::deque<std::pair<Clock::time_point, double>> clock_pairs;  // (wall, sim) for the RTF
  bool world_seen = false;
  std::string last_world;
  std::string stopped_by = "signal";
  for (;;) {
    drain();
    const Clock::time_point now = Clock::now();
    const uint32_t world_writers = ticks.reader.MatchedCount();
    if (world_writers > 0) world_seen = true;
    view.world = world_writers > 0 ? "running" : (world_seen ? "gone" : "waiting");
    view.rejected = rejections.Total();
    if (now >= next_scene) {
      next_scene = now + scene_period;
      if (view.has_tick) {
        clock_pairs.emplace_back(now, view.time_s);
        while (clock_pairs.size() > 2 && now - clock_pairs[1].first > std::chrono::seconds(1))
          clock_pairs.pop_front();
        const double wall_s =
            std::chrono::duration<double>(now - clock_pairs.front().first).count();
        view.real_time_factor =
            wall_s > 0.2 ? (view.time_s - clock_pairs.front().second) / wall_s : 0.0;
      }
      // Rebuilt when something moved or the world's state changed (a view
      // that stands still costs nothing).
      if (dirty || view.world != last_world) {
        dirty = false;
        last_world = view.world;
        const std::uint64_t t = SimNs(view.time_s);
        if (now >= next_path) {
          next_path = now + std::chrono::milliseconds(500);
          if (scene::ExtendCentrePath(view, 0.05, 4000))
            publish(kChCentrePath, 0, t, scene::CentrePathJson(view));
        }
        publish(kChViewState, 0, t, scene::ViewStateJson(view));
        if (server.HasSubscribers(kChSceneRobots))
          publish(kChSceneRobots, 0, t, scene::RobotsScene(view));
        if (server.HasSubscribers(kChSceneAgents))
          publish(kChSceneAgents, 0, t, scene::AgentsScene(view));
        if (server.HasSubscribers(kChSceneFormation))
          publish(kChSceneFormation, 0, t, scene::FormationScene(view));
        if (server.HasSubscribers(kChTf)) publish(kChTf, 0, t, scene::Transforms(view));
      }
      // The whole history at most once a second while someone is
      // subscribed, every 5 s otherwise: kept in its slot for every client
      // that subscribes later (one copy, shared by them all); a newcomer
      // gets that one at once and a fresh one within a second.
      if (now >= next_history && history.TakeChanged()) {
        next_history = now + std::chrono::seconds(server.HasSubscribers(kChHistory) ? 1 : 5);
        server.Publish(kChHistory, 0, SimNs(history.last_time_s()), history.ToText());
      }
    }
    if (control) control->Refresh();
    if (session.Stopped()) break;
    if (now >= until) {
      stopped_by = "duration";
      break;
    }
    if (o.until_done && world_seen && world_writers == 0) {
      stopped_by = "world_finished";
      break;
    }
    session.Wait(std::chrono::milliseconds(20));
  }
  server.Stop();
  if (!o.quiet) {
    const foxglove::ServerStats st = server.Stats();
    std::fprintf(stderr,
                 "formation_spy serve: stopped (%s): %lld clients (%lld refused, %lld dropped for "
                 "a full queue), %lld messages sent, %lld skipped sends, %lld not sent behind "
                 "their channel's time, %lld bad client messages; rejected DDS samples: %s\n",
                 stopped_by.c_str(), st.clients_total, st.clients_refused, st.clients_dropped,
                 st.messages_sent, st.skipped_pumps, st.behind_channel, st.bad_client_msgs,
                 rejections.Summary().c_str());
  }
  return kOk;
}

}  // namespace formation::spy
