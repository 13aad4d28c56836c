// rogue_publisher: a hostile participant for the hostile-input tests
// (docs/multiprocess.md, "Hostile input"). It joins a run's DDS domain (the same loopback
// configuration as the nodes) and publishes, on every topic of the run, samples that no node may
// use:
//
//   category      topics                               what
//   nan           tick, output, obstacles, mission     a NaN in a real field
//   inf           tick, output, obstacles, mission     +/-infinity
//   bad_id        output                               robot ids -7 and 2^31-1
//   past          tick, output                         the current step - 50
//   future        tick, output                         the current step + 1000
//   impostor      tick, output, obstacles, mission     well formed, current step,
//                                                      existing robot id
//   relay         tick                                 malformed relayed states, in
//                                                      turn: an unknown robot id, a
//                                                      robot twice, a NaN, step k
//                                                      instead of k-1
//   ready         ready                                Ready "world", "planner",
//                                                      "robot_<id>" from this process
//   oversized     tick, obstacles, mission, ready      sequences / strings longer
//                                                      than the IDL bound
//
// It learns the current step from the world's ticks (it reads
// formation/world_tick), so "past", "future" and "impostor" are relative to
// the run. Each (topic, category) has its own writer, so a node that drops a
// writer it has identified still sees the first samples of every category.
//
// Oversized samples: a writer of the real types refuses to serialize a
// sequence over its bound, so these go through writers of rogue.idl's types
// (same layout, larger bounds) registered under the real type names with no
// type information (Cyclone then matches by type name). On the receiving
// side Cyclone's deserializer (dds_stream_normalize, the path fuzz_support
// exercises) checks every sequence length against the reader's type bound
// and drops the sample before it reaches the reader history: the nodes never
// see them, so they cannot count them. The rogue reports how many readers
// each oversized writer matched (so a test can tell they were sent to the
// nodes) and the nodes' outputs show they had no effect.
//
// Usage: rogue_publisher --domain N [--seconds S] [--rate-hz R | --flood]
//                        [--robots 1,2,3] [--report FILE]
#include <dds/dds.h>
#include <signal.h>

#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "formation.h"
#include "formation_dds/config.hpp"
#include "formation_transport/qos.hpp"
#include "formation_transport/topics.hpp"
#include "rogue.h"

namespace {

namespace tp = formation::transport;

namespace dds = formation::dds;
using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};
void OnSignal(int) {
  g_stop = true;
}

[[noreturn]] void Die(const std::string& what, dds_return_t rc) {
  std::fprintf(stderr, "rogue_publisher: %s: %s\n", what.c_str(), dds_strretcode(rc));
  std::exit(1);
}

dds_entity_t Checked(dds_entity_t e, const std::string& what) {
  if (e < 0) Die(what, e);
  return e;
}

// A rogue type under the real type's name, without type information.
struct Impersonated {
  Impersonated(const dds_topic_descriptor_t& d, const char* real_name)
      : name(real_name), desc{d.m_size,     d.m_align,    d.m_flagset & ~DDS_TOPIC_XTYPES_METADATA,
                              d.m_nkeys,    name.c_str(), d.m_keys,
                              d.m_nops,     d.m_ops,      d.m_meta,
                              {nullptr, 0}, {nullptr, 0}, d.restrict_data_representation} {}
  Impersonated(const Impersonated&) = delete;
  Impersonated& operator=(const Impersonated&) = delete;
  const dds_topic_descriptor_t& Get() const { return desc; }
  std::string name;
  dds_topic_descriptor_t desc;
};

struct Writer {
  std::string topic, category;
  dds_entity_t handle = 0;
  long long written = 0, failed = 0;
};

class Rogue {
 public:
  Rogue(int domain, std::vector<int> robots, double lease_s) : robots_(std::move(robots)) {
    participant_ =
        Checked(dds_create_participant(domain, nullptr, nullptr), "dds_create_participant");
    const dds::Duration lease =
        std::chrono::duration_cast<dds::Duration>(std::chrono::duration<double>(lease_s));
    tick_qos_ = tp::qos::WorldTick(lease);
    output_qos_ = tp::qos::RobotOutput(lease);
    tick_topic_ = Topic(formation_msgs_WorldTick_desc, tp::kWorldTickTopic, tick_qos_);
    output_topic_ = Topic(formation_msgs_RobotOutput_desc, tp::kRobotOutputTopic, output_qos_);
    obstacle_topic_ = Topic(formation_msgs_ObstacleSet_desc, tp::kObstaclesTopic, obstacle_qos_);
    mission_topic_ = Topic(formation_msgs_Mission_desc, tp::kMissionTopic, mission_qos_);
    ready_topic_ = Topic(formation_msgs_Ready_desc, tp::kReadyTopic, ready_qos_);
    // Its own ticks (steps k+1, NaN poses, ...) are not the world's: without
    // ignoring them the step it aims at drifts away from the run's.
    dds_qos_t* reader_qos = dds_create_qos();
    Checked(dds_copy_qos(reader_qos, tick_qos_.get()), "tick reader qos");
    dds_qset_ignorelocal(reader_qos, DDS_IGNORELOCAL_PARTICIPANT);
    tick_reader_ =
        Checked(dds_create_reader(participant_, tick_topic_, reader_qos, nullptr), "tick reader");
    dds_delete_qos(reader_qos);
    for (const char* c : {"nan", "inf", "past", "future", "impostor", "relay"})
      Add(tick_topic_, tp::kWorldTickTopic, c, tick_qos_);
    for (const char* c : {"nan", "inf", "bad_id", "past", "future", "impostor"})
      Add(output_topic_, tp::kRobotOutputTopic, c, output_qos_);
    for (const char* c : {"nan", "inf", "impostor"})
      Add(obstacle_topic_, tp::kObstaclesTopic, c, obstacle_qos_);
    for (const char* c : {"nan", "inf", "impostor"})
      Add(mission_topic_, tp::kMissionTopic, c, mission_qos_);
    Add(ready_topic_, tp::kReadyTopic, "ready", ready_qos_);
    // Oversized: the rogue types under the real names, in topics of their own
    // entity (a participant may hold two topic entities of one name only
    // with the same type, so these live in a second participant).
    oversized_participant_ =
        Checked(dds_create_participant(domain, nullptr, nullptr), "dds_create_participant 2");
    for (auto& [real, rogue, name, qos] : std::vector<
             std::tuple<const char*, const dds_topic_descriptor_t*, std::string_view, dds::Qos*>>{
             {"formation_msgs::WorldTick", &rogue_msgs_WorldTick_desc, tp::kWorldTickTopic,
              &tick_qos_},
             {"formation_msgs::ObstacleSet", &rogue_msgs_ObstacleSet_desc, tp::kObstaclesTopic,
              &obstacle_qos_},
             {"formation_msgs::Mission", &rogue_msgs_Mission_desc, tp::kMissionTopic,
              &mission_qos_},
             {"formation_msgs::Ready", &rogue_msgs_Ready_desc, tp::kReadyTopic, &ready_qos_}}) {
      impersonated_.push_back(std::make_unique<Impersonated>(*rogue, real));
      const dds_entity_t t =
          Checked(dds_create_topic(oversized_participant_, &impersonated_.back()->Get(),
                                   std::string(name).c_str(), qos->get(), nullptr),
                  "oversized topic " + std::string(name));
      Writer w{std::string(name), "oversized",
               Checked(dds_create_writer(oversized_participant_, t, qos->get(), nullptr),
                       "oversized writer")};
      writers_.push_back(w);
    }
  }
  ~Rogue() {
    dds_delete(oversized_participant_);
    dds_delete(participant_);
  }

  // One round: a sample from every writer.
  void Round() {
    UpdateStep();
    const long long k = step_;
    for (Writer& w : writers_) {
      const dds_return_t rc = WriteOne(w, k);
      rc == DDS_RETCODE_OK ? ++w.written : ++w.failed;
    }
    ++round_;
  }

  std::string Report() const {
    std::string out = "{\"rounds\": " + std::to_string(round_) +
                      ", \"last_step_seen\": " + std::to_string(step_) + ", \"writers\": [";
    for (size_t i = 0; i < writers_.size(); ++i) {
      const Writer& w = writers_[i];
      dds_publication_matched_status_t st{};
      dds_get_publication_matched_status(w.handle, &st);
      out += std::string(i ? ", " : "") + "{\"topic\": \"" + w.topic + "\", \"category\": \"" +
             w.category + "\", \"written\": " + std::to_string(w.written) +
             ", \"failed\": " + std::to_string(w.failed) +
             ", \"matched_readers\": " + std::to_string(st.current_count) +
             ", \"max_matched_readers\": " +
             std::to_string(std::max<uint32_t>(
                 st.current_count, max_matched_.count(w.handle) ? max_matched_.at(w.handle) : 0)) +
             "}";
    }
    return out + "]}";
  }

  void TrackMatches() {
    for (const Writer& w : writers_) {
      dds_publication_matched_status_t st{};
      if (dds_get_publication_matched_status(w.handle, &st) == DDS_RETCODE_OK) {
        uint32_t& m = max_matched_[w.handle];
        m = std::max(m, st.current_count);
      }
    }
  }

 private:
  dds_entity_t Topic(const dds_topic_descriptor_t& d, std::string_view name, const dds::Qos& qos) {
    return Checked(
        dds_create_topic(participant_, &d, std::string(name).c_str(), qos.get(), nullptr),
        "topic " + std::string(name));
  }
  void Add(dds_entity_t topic, std::string_view name, const char* category, const dds::Qos& qos) {
    writers_.push_back(
        {std::string(name), category,
         Checked(dds_create_writer(participant_, topic, qos.get(), nullptr), "writer")});
  }

  void UpdateStep() {
    void* samples[4] = {};
    dds_sample_info_t infos[4];
    for (;;) {
      const dds_return_t n = dds_take(tick_reader_, samples, infos, 4, 4);
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const auto* t = static_cast<const formation_msgs_WorldTick*>(samples[i]);
        // The world's ticks are the only ones with a plausible step (ours
        // are rejected anyway); keep the latest world-looking one.
        if (t->step >= 0 && t->step < 100'000'000 && std::isfinite(t->time_s) &&
            t->step >= step_ - 10 && t->step <= step_ + 100) {
          step_ = t->step;
          poses_.assign(t->robots._buffer, t->robots._buffer + t->robots._length);
        } else if (step_ < 0 && t->step >= 0 && t->step < 100'000'000) {
          step_ = t->step;
        }
      }
      dds_return_loan(tick_reader_, samples, n);
    }
  }

  int RobotId() const { return robots_[round_ % robots_.size()]; }

  dds_return_t WriteOne(const Writer& w, long long k) {
    const double nan = std::numeric_limits<double>::quiet_NaN(),
                 inf = std::numeric_limits<double>::infinity();
    const std::string& c = w.category;
    if (c == "oversized") return WriteOversized(w, k);
    if (w.topic == tp::kWorldTickTopic) {
      std::vector<formation_msgs_RobotPose> poses = poses_;
      if (poses.empty()) {
        for (int id : robots_) poses.push_back({id, true, 0, 0, 0, 0, 0});
      }
      formation_msgs_WorldTick t{};
      t.step = c == "past" ? std::max(0LL, k - 50) : c == "future" ? k + 1000 : k + 1;
      t.time_s = t.step * 0.01;
      if (c == "nan") poses[0].x_m = nan;
      if (c == "inf") t.time_s = inf;
      t.robots._length = t.robots._maximum = static_cast<uint32_t>(poses.size());
      t.robots._buffer = poses.data();
      // A well-formed relay of every active robot, then one thing wrong.
      std::vector<formation_msgs_RelayedState> relayed;
      if (c == "relay") {
        for (const auto& p : poses) {
          if (p.active) relayed.push_back({p.robot_id, t.step - 1, 1.0, 2.0, 0.0, 0.0});
        }
        if (relayed.empty()) relayed.push_back({robots_[0], t.step - 1, 1.0, 2.0, 0.0, 0.0});
        switch (round_ % 4) {
          case 0:
            relayed[0].robot_id = 999999;  // not in the scenario
            break;
          case 1:
            relayed.push_back(relayed[0]);  // twice
            break;
          case 2:
            relayed[0].nav_vy_mps = nan;
            break;
          default:
            relayed[0].step = t.step;  // not k-1
            break;
        }
        t.relayed._length = t.relayed._maximum = static_cast<uint32_t>(relayed.size());
        t.relayed._buffer = relayed.data();
      }
      return dds_write(w.handle, &t);
    }
    if (w.topic == tp::kRobotOutputTopic) {
      formation_msgs_RobotOutput o{};
      o.robot_id = RobotId();
      o.step = c == "past" ? k - 50 : c == "future" ? k + 1000 : k;
      o.time_s = o.step * 0.01;
      o.nav_x_m = 1.0;
      if (c == "nan") o.tau_left_Nm = nan;
      if (c == "inf") o.nav_vx_mps = -inf;
      if (c == "bad_id") o.robot_id = (round_ % 2) ? -7 : std::numeric_limits<int32_t>::max();
      return dds_write(w.handle, &o);
    }
    if (w.topic == tp::kObstaclesTopic) {
      formation_msgs_Obstacle ob{99, 1, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0};
      if (c == "nan") ob.centre_x_m = nan;
      if (c == "inf") ob.radius_m = inf;
      formation_msgs_ObstacleSet set{};
      set.obstacles._length = set.obstacles._maximum = 1;
      set.obstacles._buffer = &ob;
      return dds_write(w.handle, &set);
    }
    if (w.topic == tp::kMissionTopic) {
      formation_msgs_Waypoint wp{50.0, 50.0};
      formation_msgs_Mission m{};
      m.valid_from_step = k;
      m.alpha_m = 9.0;
      m.k_sk = 1.0;
      m.k_r = 1.0;
      m.law_kind = 3;
      m.waypoint_gain_Npm = 1.0;
      m.max_force_N = 10.0;
      m.waypoint_tolerance_m = 0.1;
      m.waypoints._length = m.waypoints._maximum = 1;
      m.waypoints._buffer = &wp;
      if (c == "nan") m.alpha_m = nan;
      if (c == "inf") m.centre_x0_m = inf;
      return dds_write(w.handle, &m);
    }
    // Ready under other nodes' names.
    formation_msgs_Ready r{};
    static const char* const kNames[] = {"world", "planner"};
    const std::string node =
        round_ % 3 < 2 ? kNames[round_ % 3] : "robot_" + std::to_string(RobotId());
    std::snprintf(r.node, sizeof r.node, "%s", node.c_str());
    std::snprintf(r.role, sizeof r.role, "%s",
                  node.rfind("robot_", 0) == 0 ? "robot" : node.c_str());
    r.robot_id = -1;
    r.pid = 1;
    return dds_write(w.handle, &r);
  }

  dds_return_t WriteOversized(const Writer& w, long long k) {
    if (w.topic == tp::kWorldTickTopic) {
      std::vector<rogue_msgs_RobotPose> poses(2000, rogue_msgs_RobotPose{1, true, 0, 0, 0, 0, 0});
      rogue_msgs_WorldTick t{};
      t.step = k + 1;
      t.robots._length = t.robots._maximum = static_cast<uint32_t>(poses.size());
      t.robots._buffer = poses.data();
      return dds_write(w.handle, &t);
    }
    if (w.topic == tp::kObstaclesTopic) {
      std::vector<rogue_msgs_Obstacle> obs(40, rogue_msgs_Obstacle{1, 1, 0, 0, 0, 0, 1, 1});
      rogue_msgs_ObstacleSet set{};
      set.obstacles._length = set.obstacles._maximum = static_cast<uint32_t>(obs.size());
      set.obstacles._buffer = obs.data();
      return dds_write(w.handle, &set);
    }
    if (w.topic == tp::kMissionTopic) {
      std::vector<rogue_msgs_Waypoint> wps(600, rogue_msgs_Waypoint{1.0, 1.0});
      rogue_msgs_Mission m{};
      m.alpha_m = 3.0;
      m.k_sk = 1.0;
      m.law_kind = 3;
      m.waypoints._length = m.waypoints._maximum = static_cast<uint32_t>(wps.size());
      m.waypoints._buffer = wps.data();
      return dds_write(w.handle, &m);
    }
    rogue_msgs_Ready r{};
    std::memset(r.node, 'x', 200);  // 200 characters: the bound is 64
    std::snprintf(r.role, sizeof r.role, "tool");
    return dds_write(w.handle, &r);
  }

  std::vector<int> robots_;
  dds_entity_t participant_ = 0, oversized_participant_ = 0;
  dds::Qos tick_qos_, output_qos_, obstacle_qos_ = tp::qos::ObstacleSet(),
                                   mission_qos_ = tp::qos::Mission(), ready_qos_ = tp::qos::Ready();
  dds_entity_t tick_topic_ = 0, output_topic_ = 0, obstacle_topic_ = 0, mission_topic_ = 0,
               ready_topic_ = 0;
  dds_entity_t tick_reader_ = 0;
  std::vector<Writer> writers_;
  std::vector<std::unique_ptr<Impersonated>> impersonated_;
  std::map<dds_entity_t, uint32_t> max_matched_;
  std::vector<formation_msgs_RobotPose> poses_;
  long long step_ = -1;
  long long round_ = 0;
};

std::vector<int> ParseIds(const std::string& list) {
  std::vector<int> ids;
  size_t pos = 0;
  while (pos < list.size()) {
    const size_t comma = list.find(',', pos);
    const std::string item =
        list.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    size_t used = 0;
    int id = 0;
    try {
      id = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size())
      throw CLI::ValidationError("--robots", "not a robot id: '" + item + "'");
    ids.push_back(id);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  if (ids.empty()) throw CLI::ValidationError("--robots", "no robot ids");
  return ids;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "rogue_publisher: joins a formation run's DDS domain and publishes samples no node may use\n"
      "(NaN/inf values, bad robot ids, steps from the past and the future, well-formed samples\n"
      "under other nodes' robot ids and names, oversized sequences) on every topic. For the\n"
      "hostile-input tests (tests/reliability/hostile)."};
  int domain = 0;
  double seconds = 10.0, rate_hz = 50.0, lease_s = 1.0;
  bool flood = false;
  std::string robots = "1,2,3", report;
  app.add_option("--domain", domain, "DDS domain id of the run")
      ->required()
      ->check(CLI::Range(0, 230));
  app.add_option("--seconds", seconds, "how long to publish [s]")->check(CLI::Range(0.1, 3600.0));
  app.add_option("--rate-hz", rate_hz, "rounds per second (one sample per topic and category each)")
      ->check(CLI::Range(0.1, 100000.0));
  app.add_flag("--flood", flood, "as many rounds as the writers accept (overrides --rate-hz)");
  app.add_option("--robots", robots, "robot ids to impersonate, comma-separated (the run's)");
  app.add_option("--lease", lease_s,
                 "liveliness lease, as the run's (--lease of run_scenario.sh) [s]")
      ->check(CLI::Range(0.05, 3600.0));
  app.add_option("--report", report, "write what was sent (JSON) to this file");
  CLI11_PARSE(app, argc, argv);
  std::vector<int> ids;
  try {
    ids = ParseIds(robots);
  } catch (const CLI::Error& e) {
    return app.exit(e);
  }
  signal(SIGINT, OnSignal);
  signal(SIGTERM, OnSignal);
  formation::dds::ConfigureLoopbackIfUnset(64);
  Rogue rogue(domain, ids, lease_s);
  const Clock::time_point start = Clock::now(),
                          end = start + std::chrono::duration_cast<Clock::duration>(
                                            std::chrono::duration<double>(seconds));
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz));
  Clock::time_point next = start, next_track = start;
  while (!g_stop && Clock::now() < end) {
    rogue.Round();
    if (Clock::now() >= next_track) {
      rogue.TrackMatches();
      next_track += std::chrono::milliseconds(200);
    }
    if (!flood) {
      next += period;
      std::this_thread::sleep_until(next);
    }
  }
  rogue.TrackMatches();
  const std::string r = rogue.Report();
  if (!report.empty()) {
    std::ofstream(report) << r << "\n";
  }
  std::printf("%s\n", r.c_str());
  return 0;
}
