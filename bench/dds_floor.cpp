// formation_dds_floor: the DDS part of a lockstep step and nothing else,
// with the project's topics, message types and QoS profiles
// (transport/protocol/include/formation_transport/qos.hpp):
//   world  -> WorldTick{k, N poses}
//   robot i: takes tick k, waits for every peer's RobotOutput k-1 (as
//            robot_node does), publishes RobotOutput k
//   world waits for all N outputs k, then publishes tick k+1.
// No navigation, no tracking, no recording: the steps per second it reaches
// are the "speed of light" the real nodes are compared with.
//
// --exchange chooses who reads what:
//   direct (default) as above: each robot reads the tick and every peer's
//                    output, N^2 deliveries a step (the nodes' exchange);
//   star             the tick out, each robot's output back to the world;
//                    robots read no peer (2N deliveries);
//   relay            as star, but the world's tick also carries every
//                    robot's output of step k-1 (bench/floor.idl RelayTick:
//                    the poses plus N PeerState records), the tick a world
//                    relaying the peers' states would send.
//
// --discovery hub (star and relay only): robots discover only the world, not
// each other (FloorConfigXml below; the configuration run_scenario.sh gives
// relay runs); mesh (default): every process discovers every other one.
//
//   formation_dds_floor --robots 8 --steps 2000 [--exchange relay] [--discovery hub]
//                       [--domain D] [--runs 3]
//
// The world forks and execs one process per robot (this same binary with
// --role robot) on its own DDS domain with the loopback configuration, and
// prints one line of JSON per run.
#include <CLI/CLI.hpp>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "floor.h"
#include "formation_io/command_line.hpp"
#include "formation_launch/participant_plan.hpp"
#include "formation_transport/transport.hpp"

namespace formation::transport {
// The relay tick is a topic of this benchmark only.
template <>
struct TopicTraits<formation_bench_RelayTick> {
  static constexpr std::string_view kName = "formation_bench/relay_tick";
  static const dds_topic_descriptor_t& Descriptor() { return formation_bench_RelayTick_desc; }
  static dds::Qos DefaultQos() { return qos::WorldTick(); }
};
}  // namespace formation::transport

namespace {

namespace tp = formation::transport;

namespace dds = formation::dds;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string role = "world";
  int robots = 4;
  int id = 0;
  long long steps = 2000;
  long long warmup = 200;
  int domain = 0;
  int runs = 1;
  double lease_s = 1.0;
  double timeout_s = 60.0;
  std::string exchange = "direct";  ///< direct, star or relay (see the top of the file)
  bool no_peers = false;            ///< robots do not read each other's outputs (star and relay)
  bool listeners = false;  ///< handle samples in data-available listeners instead of waitsets
  std::string discovery = "mesh";  ///< mesh (every process finds every other) or hub (see below)
  bool own_config = false;         ///< CYCLONEDDS_URI was unset: the world configures every process
};

/// The loopback configuration of one process of the run. mesh: the nodes'
/// own (dds::LoopbackConfigXml: automatic participant index, unicast
/// discovery probing the discovery port of every index up to
/// MaxAutoParticipantIndex on 127.0.0.1), so every participant discovers
/// every other one: (N + 1)^2 participant and endpoint exchanges. hub (star
/// and relay need no peer), as launch_scripts/run_scenario.sh --discovery hub
/// configures the nodes (transport/config/loopback.xml):
///   - the world takes the fixed participant index kHubIndex, above every
///     automatic one, and probes every index;
///   - a robot takes an automatic index (the first free one: no race with
///     the world, and a port another socket holds is skipped) and sends its
///     participant announcement only to the world's discovery port, so
///     robots never discover each other: N + 1 exchanges instead of
///     (N + 1)^2;
///   - robots announce no topics (EnableTopicDiscoveryEndpoints false: the
///     world announces the same ones, which is all a tool needs);
///   - receive buffers of up to 8 MiB (the kernel caps them at
///     net.core.rmem_max): the world's discovery socket, which every robot
///     talks to at once, overflowed at 96 robots with Cyclone's 1 MiB request.
/// The world's fixed participant index; its discovery port is the launcher's
/// port plan (formation_launch/participant_plan.hpp).
constexpr int kHubIndex = dds::kMaxLoopbackParticipants - 1;
void Replace(std::string& xml, const std::string& what, const std::string& with) {
  const std::size_t at = xml.find(what);
  if (at == std::string::npos) throw std::logic_error("FloorConfigXml: no " + what);
  xml.replace(at, what.size(), with);
}
std::string FloorConfigXml(const Options& o, bool world) {
  const int max_participants = std::min(o.robots + 8, kHubIndex);
  std::string xml = dds::LoopbackConfigXml(max_participants);
  if (o.discovery == "mesh") return xml;
  Replace(xml, "</Discovery>",
          "</Discovery><Internal><SocketReceiveBufferSize min=\"default\" "
          "max=\"8MiB\"/></Internal>");
  if (world) {
    Replace(xml, "<ParticipantIndex>auto</ParticipantIndex>",
            "<ParticipantIndex>" + std::to_string(kHubIndex) + "</ParticipantIndex>");
  } else {
    const int world_port = formation::launch::DiscoveryPort(o.domain, kHubIndex);
    Replace(xml, "<Peers><Peer Address=\"127.0.0.1\"/></Peers>",
            "<Peers><Peer Address=\"127.0.0.1:" + std::to_string(world_port) + "\"/></Peers>");
    Replace(xml, "<EnableTopicDiscoveryEndpoints>true</EnableTopicDiscoveryEndpoints>",
            "<EnableTopicDiscoveryEndpoints>false</EnableTopicDiscoveryEndpoints>");
  }
  return xml;
}

dds::Duration Seconds(double s) {
  return std::chrono::duration_cast<dds::Duration>(std::chrono::duration<double>(s));
}

/// The output reader's QoS: the profile, and, as in robot_node
/// (qos::RobotOutputReader), a robot does not receive its own outputs.
dds::Qos OwnOutputsIgnored(dds::Duration lease) {
  dds::Qos q = tp::qos::RobotOutput(lease);
  dds_qset_ignorelocal(q.get(), DDS_IGNORELOCAL_PARTICIPANT);
  return q;
}

/// The world's tick of step k: the poses, and for the relay every robot's
/// last output (the outputs of step k-1).
struct TickContent {
  std::vector<formation_msgs_RobotPose> poses;
  std::vector<formation_bench_RelayPose> relay_poses;
  std::vector<formation_bench_PeerState> peers;     ///< what the tick being sent carries
  std::vector<formation_bench_PeerState> received;  ///< the outputs of the current step

  explicit TickContent(int robots)
      : poses(static_cast<size_t>(robots)),
        relay_poses(static_cast<size_t>(robots)),
        peers(static_cast<size_t>(robots)) {
    for (int i = 0; i < robots; ++i) {
      poses[static_cast<size_t>(i)] = {i, true, 0, 0, 0, 0, 0};
      relay_poses[static_cast<size_t>(i)] = {i, true, 0, 0, 0, 0, 0};
      peers[static_cast<size_t>(i)] = {};
      peers[static_cast<size_t>(i)].robot_id = i;
      peers[static_cast<size_t>(i)].waypoint_index = -1;
    }
    received = peers;
  }
  /// An output of the current step, relayed in the next tick (not in a
  /// repetition of the current one, which keeps what it carried).
  void Keep(const formation_msgs_RobotOutput& out) {
    formation_bench_PeerState& p = received[static_cast<size_t>(out.robot_id)];
    p.robot_id = out.robot_id;
    p.nav_x_m = out.nav_x_m;
    p.nav_y_m = out.nav_y_m;
    p.nav_vx_mps = out.nav_vx_mps;
    p.nav_vy_mps = out.nav_vy_mps;
    p.centre_x_m = out.centre_x_m;
    p.centre_y_m = out.centre_y_m;
    p.centre_vx_mps = out.centre_vx_mps;
    p.centre_vy_mps = out.centre_vy_mps;
    p.waypoint_index = out.waypoint_index;
    p.zone_phase = out.zone_phase;
    p.inside_mask = out.inside_mask;
    p.batch_started = out.batch_started;
  }
  void Fill(formation_msgs_WorldTick& t, long long k) {
    t = {};
    t.step = k;
    t.time_s = 0.01 * static_cast<double>(k);
    t.robots._maximum = t.robots._length = static_cast<uint32_t>(poses.size());
    t.robots._buffer = poses.data();
    t.robots._release = false;
  }
  void Fill(formation_bench_RelayTick& t, long long k) {
    peers = received;
    t = {};
    t.step = k;
    t.time_s = 0.01 * static_cast<double>(k);
    t.robots._maximum = t.robots._length = static_cast<uint32_t>(relay_poses.size());
    t.robots._buffer = relay_poses.data();
    t.robots._release = false;
    t.peers._maximum = t.peers._length = static_cast<uint32_t>(peers.size());
    t.peers._buffer = peers.data();
    t.peers._release = false;
  }
};

/// Relay: a robot checks that the tick of step k carries every peer's output
/// of step k-1 (the robots' nav_x_m is their id, nav_y_m their step), so the
/// relay is measured carrying real data. Always true for a WorldTick.
bool PeersRelayed(const formation_msgs_WorldTick&, int) {
  return true;
}
bool PeersRelayed(const formation_bench_RelayTick& t, int robots) {
  if (t.step == 0) return true;
  if (t.peers._length != static_cast<uint32_t>(robots)) return false;
  for (uint32_t j = 0; j < t.peers._length; ++j) {
    const formation_bench_PeerState& p = t.peers._buffer[j];
    if (p.robot_id != static_cast<int32_t>(j) || p.nav_x_m != static_cast<double>(j) ||
        p.nav_y_m != static_cast<double>(t.step - 1))
      return false;
  }
  return true;
}

formation_msgs_RobotOutput MakeOutput(int id, long long step) {
  formation_msgs_RobotOutput out{};
  out.robot_id = id;
  out.step = step;
  out.time_s = 0.01 * static_cast<double>(step);
  out.nav_x_m = id;
  out.nav_y_m = static_cast<double>(step);
  out.waypoint_index = -1;
  return out;
}

/// One robot: answers every tick once it holds every peer's previous output.
template <class Tick>
int RunRobot(const Options& o) {
  dds::Participant participant(o.domain);
  const dds::Duration lease = Seconds(o.lease_s);
  auto tick_topic = tp::MakeTopic<Tick>(participant, tp::qos::WorldTick(lease));
  auto out_topic =
      tp::MakeTopic<formation_msgs_RobotOutput>(participant, tp::qos::RobotOutput(lease));
  dds::Reader<Tick> ticks(participant, tick_topic, tp::qos::WorldTick(lease), 4);
  // Without the peer exchange there is no output reader at all (a reader
  // that is never read would still receive every peer's samples).
  std::optional<dds::Reader<formation_msgs_RobotOutput>> outputs;
  if (!o.no_peers) outputs.emplace(participant, out_topic, OwnOutputsIgnored(lease), 64);
  dds::Writer<formation_msgs_RobotOutput> writer(participant, out_topic,
                                                 tp::qos::RobotOutput(lease));
  dds::ReadCondition tick_cond(ticks);
  std::optional<dds::ReadCondition> out_cond;
  if (outputs) out_cond.emplace(*outputs);
  dds::WaitSet waitset(participant);
  waitset.Attach(tick_cond, 1);
  if (out_cond) waitset.Attach(*out_cond, 2);
  tp::Barrier barrier(participant, tp::Barrier::RobotNodeName(o.id), "robot", o.id);
  const auto n_peers = static_cast<uint32_t>(o.no_peers ? 0 : o.robots - 1);
  if (!ticks.WaitForMatched(1, Seconds(o.timeout_s)) ||
      !writer.WaitForMatched(n_peers + 1, Seconds(o.timeout_s)) ||
      (outputs && !outputs->WaitForMatched(n_peers, Seconds(o.timeout_s)))) {
    std::fprintf(stderr, "robot %d: not matched\n", o.id);
    return 1;
  }
  barrier.Announce();
  // Latest step received from each peer (robot ids 0..N-1).
  std::vector<long long> peer_step(static_cast<size_t>(o.robots), -1);
  long long last = -1;
  formation_msgs_RobotOutput last_out{};
  dds_attach_t triggered[4];
  const long long total = o.warmup + o.steps;
  Clock::time_point idle_since = Clock::now();
  while (last + 1 < total) {
    if (Clock::now() - idle_since > Seconds(o.timeout_s)) {
      std::fprintf(stderr, "robot %d: no tick after step %lld\n", o.id, last);
      return 1;
    }
    long long tick = -1;
    bool repeated = false;
    bool relayed = true;
    ticks.Take([&](const Tick& t, const dds_sample_info_t& info) {
      if (info.valid_data && t.step == last + 1) {
        tick = t.step;
        relayed = PeersRelayed(t, o.robots);
      }
      if (info.valid_data && t.step == last && last >= 0) repeated = true;
    });
    if (!relayed) {
      std::fprintf(stderr, "robot %d: tick %lld lacks the peers' outputs of step %lld\n", o.id,
                   tick, tick - 1);
      return 1;
    }
    // A repeated tick: someone missed our last output (a volatile sample
    // written just after matching can be lost, docs/dds.md): send it again.
    if (repeated && tick < 0) writer.Write(last_out);
    auto drain = [&] {
      if (!outputs) return;
      outputs->Take([&](const formation_msgs_RobotOutput& out, const dds_sample_info_t& info) {
        if (info.valid_data && out.robot_id >= 0 && out.robot_id < o.robots) {
          peer_step[static_cast<size_t>(out.robot_id)] =
              std::max<long long>(peer_step[static_cast<size_t>(out.robot_id)], out.step);
        }
      });
    };
    drain();
    if (tick < 0) {
      waitset.Wait(triggered, std::chrono::milliseconds(100));
      continue;
    }
    // Every peer's output of the previous step (the exchange of this one).
    auto have_peers = [&] {
      for (int j = 0; j < o.robots && !o.no_peers; ++j) {
        if (j != o.id && peer_step[static_cast<size_t>(j)] < tick - 1) return false;
      }
      return true;
    };
    const Clock::time_point give_up = Clock::now() + Seconds(o.timeout_s);
    Clock::time_point resend = Clock::now() + std::chrono::milliseconds(500);
    while (!have_peers()) {
      if (last >= 0 && Clock::now() > resend) {  // a peer may have missed it
        writer.Write(last_out);
        resend = Clock::now() + std::chrono::milliseconds(500);
      }
      if (Clock::now() > give_up) {
        std::fprintf(stderr, "robot %d: no peer outputs for step %lld\n", o.id, tick - 1);
        return 1;
      }
      waitset.Wait(triggered, std::chrono::milliseconds(100));
      drain();
    }
    const formation_msgs_RobotOutput out = MakeOutput(o.id, tick);
    writer.Write(out);
    last_out = out;
    last = tick;
    idle_since = Clock::now();
  }
  writer.WaitForAcks(std::chrono::seconds(2));
  return 0;
}

/// One robot, listener variant: the same exchange, with every sample handled
/// on Cyclone's receive thread (dds::DataListener) and the main thread only
/// watching for time-outs and lost samples.
template <class Tick>
int RunRobotListeners(const Options& o) {
  dds::Participant participant(o.domain);
  const dds::Duration lease = Seconds(o.lease_s);
  auto tick_topic = tp::MakeTopic<Tick>(participant, tp::qos::WorldTick(lease));
  auto out_topic =
      tp::MakeTopic<formation_msgs_RobotOutput>(participant, tp::qos::RobotOutput(lease));
  dds::Reader<Tick> ticks(participant, tick_topic, tp::qos::WorldTick(lease), 4);
  std::optional<dds::Reader<formation_msgs_RobotOutput>> outputs;
  if (!o.no_peers) outputs.emplace(participant, out_topic, OwnOutputsIgnored(lease), 64);
  dds::Writer<formation_msgs_RobotOutput> writer(participant, out_topic,
                                                 tp::qos::RobotOutput(lease));
  tp::Barrier barrier(participant, tp::Barrier::RobotNodeName(o.id), "robot", o.id);
  const auto n_peers = static_cast<uint32_t>(o.no_peers ? 0 : o.robots - 1);
  if (!ticks.WaitForMatched(1, Seconds(o.timeout_s)) ||
      !writer.WaitForMatched(n_peers + 1, Seconds(o.timeout_s)) ||
      (outputs && !outputs->WaitForMatched(n_peers, Seconds(o.timeout_s)))) {
    std::fprintf(stderr, "robot %d: not matched\n", o.id);
    return 1;
  }
  std::mutex mutex;
  std::condition_variable progress;
  std::vector<long long> peer_step(static_cast<size_t>(o.robots), -1);
  long long last = -1, pending = -1;
  formation_msgs_RobotOutput last_out{};
  const long long total = o.warmup + o.steps;
  bool resend = false;
  bool broken = false;  // a relay tick without the peers' outputs
  // Takes what has arrived and answers the pending tick once every peer's
  // previous output is in. Our own write re-enters it (our reader is local):
  // the re-entry returns at once.
  auto pump = [&] {
    const dds::ReentryGuard guard;
    if (!guard.entered()) return;
    std::lock_guard<std::mutex> lock(mutex);
    ticks.Take([&](const Tick& t, const dds_sample_info_t& info) {
      if (info.valid_data && t.step == last + 1) {
        pending = t.step;
        broken = broken || !PeersRelayed(t, o.robots);
      }
      if (info.valid_data && t.step == last && last >= 0) resend = true;
    });
    if (broken) {
      progress.notify_one();
      return;
    }
    if (outputs) {
      outputs->Take([&](const formation_msgs_RobotOutput& out, const dds_sample_info_t& info) {
        if (info.valid_data && out.robot_id >= 0 && out.robot_id < o.robots) {
          auto& step = peer_step[static_cast<size_t>(out.robot_id)];
          step = std::max<long long>(step, out.step);
        }
      });
    }
    if (resend && pending < 0) writer.Write(last_out);
    resend = false;
    if (pending < 0) return;
    for (int j = 0; j < o.robots && !o.no_peers; ++j) {
      if (j != o.id && peer_step[static_cast<size_t>(j)] < pending - 1) return;
    }
    const formation_msgs_RobotOutput out = MakeOutput(o.id, pending);
    last_out = out;
    last = pending;
    pending = -1;
    writer.Write(out);
    // Only the end wakes the main thread (a wake-up per step would cost what
    // the listener saves); it checks for stalls every 100 ms.
    if (last + 1 == total) progress.notify_one();
  };
  dds::DataListener tick_listener(ticks.Handle(), pump);
  std::optional<dds::DataListener> out_listener;
  if (outputs) out_listener.emplace(outputs->Handle(), pump);
  barrier.Announce();
  pump();  // samples that arrived before the listeners were set
  long long seen = -1;
  Clock::time_point since = Clock::now();
  std::unique_lock<std::mutex> lock(mutex);
  while (last + 1 < total) {
    progress.wait_for(lock, std::chrono::milliseconds(100));
    if (broken) {
      std::fprintf(stderr, "robot %d: a tick after step %lld lacks the peers' outputs\n", o.id,
                   last);
      return 1;
    }
    if (last != seen) {
      seen = last;
      since = Clock::now();
      continue;
    }
    if (Clock::now() - since > Seconds(o.timeout_s)) {
      std::fprintf(stderr, "robot %d: stuck after step %lld\n", o.id, last);
      return 1;
    }
    if (last >= 0 && Clock::now() - since > std::chrono::milliseconds(500)) {
      writer.Write(last_out);  // a peer may have missed it
      since = Clock::now();
    }
  }
  lock.unlock();
  writer.WaitForAcks(std::chrono::seconds(2));
  return 0;
}

/// CPU seconds of the terminated children so far.
double ChildrenCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double SelfCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

template <class Tick>
int RunWorld(const Options& o) {
  const Clock::time_point launch = Clock::now();
  const double children_cpu0 = ChildrenCpuSeconds();
  const double self_cpu0 = SelfCpuSeconds();
  // Children first, so that discovery runs while the world starts.
  std::vector<pid_t> pids;
  for (int i = 0; i < o.robots; ++i) {
    const pid_t pid = fork();
    if (pid < 0) {
      std::perror("fork");
      return 1;
    }
    if (pid == 0) {
      const std::string n = std::to_string(o.robots), id = std::to_string(i),
                        steps = std::to_string(o.steps), warmup = std::to_string(o.warmup),
                        domain = std::to_string(o.domain), lease = std::to_string(o.lease_s),
                        timeout = std::to_string(o.timeout_s);
      Options child = o;
      child.id = i;
      if (o.own_config) setenv("CYCLONEDDS_URI", FloorConfigXml(child, false).c_str(), 1);
      execl("/proc/self/exe", "formation_dds_floor", "--role", "robot", "--robots", n.c_str(),
            "--id", id.c_str(), "--steps", steps.c_str(), "--warmup", warmup.c_str(), "--domain",
            domain.c_str(), "--lease", lease.c_str(), "--exchange", o.exchange.c_str(), "--timeout",
            timeout.c_str(), o.listeners ? "--listeners" : "--waitsets", "--discovery",
            o.discovery.c_str(), static_cast<char*>(nullptr));
      std::perror("execl");
      _exit(127);
    }
    pids.push_back(pid);
  }
  int rc = 0;
  double rate = 0.0, startup_s = 0.0;
  {
    dds::Participant participant(o.domain);
    const dds::Duration lease = Seconds(o.lease_s);
    auto tick_topic = tp::MakeTopic<Tick>(participant, tp::qos::WorldTick(lease));
    auto out_topic =
        tp::MakeTopic<formation_msgs_RobotOutput>(participant, tp::qos::RobotOutput(lease));
    dds::Writer<Tick> writer(participant, tick_topic, tp::qos::WorldTick(lease));
    dds::Reader<formation_msgs_RobotOutput> outputs(participant, out_topic,
                                                    tp::qos::RobotOutput(lease), 64);
    dds::ReadCondition out_cond(outputs);
    dds::WaitSet waitset(participant);
    waitset.Attach(out_cond, 1);
    tp::Barrier barrier(participant, "world", "world");
    const auto n = static_cast<uint32_t>(o.robots);
    std::set<std::string> expected;
    for (int i = 0; i < o.robots; ++i) expected.insert(tp::Barrier::RobotNodeName(i));
    if (!outputs.WaitForMatched(n, Seconds(o.timeout_s)) ||
        !writer.WaitForMatched(n, Seconds(o.timeout_s)) ||
        !barrier.WaitForReady(expected, Seconds(o.timeout_s)).empty()) {
      std::fprintf(stderr, "world: robots not ready\n");
      rc = 1;
    } else {
      TickContent content(o.robots);
      std::vector<char> answered(static_cast<size_t>(o.robots));
      dds_attach_t triggered[4];
      Clock::time_point start{};
      const long long total = o.warmup + o.steps;
      long long repeats = 0;
      if (o.listeners) {
        // Listener variant: the last output of step k publishes tick k+1 on
        // the receive thread; this thread only watches for lost samples.
        std::mutex mutex;
        std::condition_variable progress;
        long long k = 0;
        int missing = o.robots;
        bool done = false;
        Tick tick{};
        auto publish = [&] {
          if (k == 1) startup_s = std::chrono::duration<double>(Clock::now() - launch).count();
          if (k == o.warmup) start = Clock::now();
          content.Fill(tick, k);
          std::fill(answered.begin(), answered.end(), 0);
          missing = o.robots;
          writer.Write(tick);
        };
        auto pump = [&] {
          std::lock_guard<std::mutex> lock(mutex);
          if (done) return;
          outputs.Take([&](const formation_msgs_RobotOutput& out, const dds_sample_info_t& info) {
            if (!info.valid_data || out.step != k || out.robot_id < 0 || out.robot_id >= o.robots)
              return;
            char& a = answered[static_cast<size_t>(out.robot_id)];
            if (!a) {
              a = 1;
              --missing;
              content.Keep(out);
            }
          });
          if (missing > 0) return;
          if (k + 1 == total) {
            done = true;
            progress.notify_one();  // only the end wakes the main thread (see the robots)
          } else {
            ++k;
            publish();
          }
        };
        dds::DataListener listener(outputs.Handle(), pump);
        std::unique_lock<std::mutex> lock(mutex);
        publish();
        long long seen = 0;
        Clock::time_point since = Clock::now();
        while (!done) {
          progress.wait_for(lock, std::chrono::milliseconds(100));
          if (k != seen || done) {
            seen = k;
            since = Clock::now();
            continue;
          }
          if (Clock::now() - since > Seconds(o.timeout_s)) {
            std::fprintf(stderr, "world: step %lld: %d robots silent\n", k, missing);
            rc = 1;
            break;
          }
          if (Clock::now() - since > std::chrono::milliseconds(500)) {
            writer.Write(tick);  // a lost sample (see the robots): ask again
            ++repeats;
            since = Clock::now();
          }
        }
      }
      for (long long k = 0; k < total && rc == 0 && !o.listeners; ++k) {
        // Start-up: launch to the first step answered by every robot.
        if (k == 1) startup_s = std::chrono::duration<double>(Clock::now() - launch).count();
        if (k == o.warmup) start = Clock::now();
        Tick tick{};
        content.Fill(tick, k);
        writer.Write(tick);
        std::fill(answered.begin(), answered.end(), 0);
        int missing = o.robots;
        const Clock::time_point give_up = Clock::now() + Seconds(o.timeout_s);
        Clock::time_point repeat = Clock::now() + std::chrono::milliseconds(500);
        while (missing > 0) {
          if (Clock::now() > repeat) {  // a lost sample (see the robots): ask again
            writer.Write(tick);
            ++repeats;
            repeat = Clock::now() + std::chrono::milliseconds(500);
          }
          outputs.Take([&](const formation_msgs_RobotOutput& out, const dds_sample_info_t& info) {
            if (!info.valid_data || out.step != k || out.robot_id < 0 || out.robot_id >= o.robots)
              return;
            char& a = answered[static_cast<size_t>(out.robot_id)];
            if (!a) {
              a = 1;
              --missing;
              content.Keep(out);
            }
          });
          if (missing == 0) break;
          if (Clock::now() > give_up) {
            std::fprintf(stderr, "world: step %lld: %d robots silent\n", k, missing);
            rc = 1;
            break;
          }
          waitset.Wait(triggered, std::chrono::milliseconds(100));
        }
      }
      const double wall = std::chrono::duration<double>(Clock::now() - start).count();
      rate = static_cast<double>(o.steps) / wall;
      if (repeats > 0) std::fprintf(stderr, "world: %lld ticks repeated (lost samples)\n", repeats);
    }
  }
  for (pid_t pid : pids) {
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) rc = rc == 0 ? 1 : rc;
  }
  const double cpu = ChildrenCpuSeconds() - children_cpu0 + SelfCpuSeconds() - self_cpu0;
  std::printf(
      "{\"robots\": %d, \"steps\": %lld, \"steps_per_s\": %.1f, \"startup_s\": %.3f, "
      "\"cpu_s_total\": %.3f, \"exchange\": \"%s\", \"discovery\": \"%s\", \"peers\": %s, "
      "\"listeners\": %s, "
      "\"ok\": %s}\n",
      o.robots, o.steps, rate, startup_s, cpu, o.exchange.c_str(), o.discovery.c_str(),
      o.no_peers ? "false" : "true", o.listeners ? "true" : "false", rc == 0 ? "true" : "false");
  std::fflush(stdout);
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (const char* env = std::getenv("FORMATION_DDS_DOMAIN")) o.domain = std::atoi(env);
  CLI::App app{"formation_dds_floor: lockstep DDS exchange alone (world + N robot processes)"};
  app.add_option("--role", o.role, "world (default; starts the robots) or robot")
      ->check(CLI::IsMember({"world", "robot"}));
  app.add_option("--robots", o.robots, "number of robot processes")->check(CLI::Range(1, 110));
  app.add_option("--id", o.id, "robot id (role robot)");
  app.add_option("--steps", o.steps, "measured steps");
  app.add_option("--warmup", o.warmup, "steps before the measurement");
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 230));
  app.add_option("--runs", o.runs, "launches (one JSON line each)");
  app.add_option("--lease", o.lease_s, "liveliness lease [s]");
  app.add_option("--timeout", o.timeout_s,
                 "how long the start-up matching and a step may take before the run fails [s] "
                 "(default 60)")
      ->check(CLI::Range(1.0, 3600.0));
  app.add_option("--exchange", o.exchange,
                 "direct (default: robots read every peer's output), star (robots read only the "
                 "ticks) or relay (star, the tick carrying every robot's output of step k-1)")
      ->check(CLI::IsMember({"direct", "star", "relay"}));
  bool no_peers = false;
  app.add_flag("--no-peers", no_peers, "the same as --exchange star");
  app.add_flag("--listeners,!--waitsets", o.listeners,
               "handle samples in data-available listeners (default: waitsets, as the nodes)");
  app.add_option("--discovery", o.discovery,
                 "mesh (default: every process discovers every other) or hub (robots discover "
                 "only the world; star and relay only; ignored when CYCLONEDDS_URI is set)")
      ->check(CLI::IsMember({"mesh", "hub"}));
  if (const auto exit_code = formation::io::ParseCommandLine(app, argc, argv)) return *exit_code;
  if (no_peers) o.exchange = "star";
  o.no_peers = o.exchange != "direct";
  if (o.discovery == "hub" && !o.no_peers) {
    std::fprintf(stderr, "--discovery hub needs --exchange star or relay (robots read peers)\n");
    return 2;
  }
  // 1 world + N robots; MaxAutoParticipantIndex = N + 7 (103 for N = 96). A
  // robot's configuration is set by the world before exec (FloorConfigXml).
  if (std::getenv("CYCLONEDDS_URI") == nullptr) {
    o.own_config = true;
    setenv("CYCLONEDDS_URI", FloorConfigXml(o, o.role == "world").c_str(), 1);
  }
  const bool relay = o.exchange == "relay";
  if (o.role == "robot") {
    if (relay) {
      return o.listeners ? RunRobotListeners<formation_bench_RelayTick>(o)
                         : RunRobot<formation_bench_RelayTick>(o);
    }
    return o.listeners ? RunRobotListeners<formation_msgs_WorldTick>(o)
                       : RunRobot<formation_msgs_WorldTick>(o);
  }
  int rc = 0;
  for (int r = 0; r < o.runs; ++r)
    rc |= relay ? RunWorld<formation_bench_RelayTick>(o) : RunWorld<formation_msgs_WorldTick>(o);
  return rc;
}
