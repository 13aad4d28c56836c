// A robot's DDS wiring: what it reads (world_tick, peers' robot_output,
// obstacles, mission), what it writes (its robot_output), who may write
// what it reads (nodes::Admission), and the start-up handshake. The
// exchange of each step is nodes::RobotExchange's, the on-board step
// nodes::RobotSoftware's. Exchange relay: no robot_output reader at all
// (the peers' states come in the world's tick), and the start-up matches
// the world only.
#include "robot.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <climits>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "formation_io/scenario_file.hpp"
#include "formation_nodes/admission.hpp"
#include "formation_nodes/endpoints.hpp"
#include "formation_nodes/robot_exchange.hpp"
#include "formation_transport/convert.hpp"
#include "formation_transport/transport.hpp"

namespace formation::robot {
namespace {

namespace tp = formation::transport;

namespace runtime = formation::runtime;

namespace dds = formation::dds;
namespace timing = formation::runtime::timing;
using Clock = std::chrono::steady_clock;
using nodes::Source;
using nodes::Verdict;

template <class Map>
std::vector<typename Map::key_type> Keys(const Map& map) {
  std::vector<typename Map::key_type> keys;
  for (const auto& entry : map) keys.push_back(entry.first);
  return keys;
}

struct WorldLost : std::runtime_error {
  WorldLost()
      : std::runtime_error(
            "world_node lost (no live tick writer within the lease): stopping the wheels") {}
};

const RobotSpec& SpecOf(const Scenario& scenario, const RobotOptions& options) {
  for (const RobotSpec& r : scenario.robots) {
    if (r.id == options.robot_id) return r;
  }
  throw io::ScenarioError(options.scenario_path + ": no robot with id " +
                          std::to_string(options.robot_id) + " (--id)");
}

/// Waitset tags of the robot's thread.
enum Tag : dds_attach_t {
  kTickTag = 1,
  kOutputTag,
  kSetupTag,
  kObstacleTag,
  kShutdownTag,
  kWakeTag,
};

/// A robot's DDS endpoints, each built from the participant, the rejection
/// log, the scenario and the options alone. Relay: no robot_output reader
/// (the peers' states come in the tick).
struct RobotEndpoints {
  RobotEndpoints(const dds::Participant& participant, tp::RejectionLog& rejections,
                 const Scenario& scenario, const RobotOptions& options, bool relay)
      : ticks(participant, rejections, nodes::topic_rules::kWorldTickAtRobot,
              {.topic_qos = tp::qos::WorldTick(options.node.lease()),
               .reader_qos = tp::qos::WorldTickReader(options.node.lease()),
               .batch = 16,
               .check = {}}),
        obstacles(participant, rejections, nodes::topic_rules::kObstaclesAtRobot,
                  {.topic_qos = tp::TopicTraits<formation_msgs_ObstacleSet>::DefaultQos(),
                   .reader_qos = tp::qos::ObstacleSetReader(),
                   .batch = 8,
                   .check = tp::CheckObstacleSet}),
        missions(participant, rejections, nodes::topic_rules::kMissionAtRobot,
                 {.topic_qos = tp::TopicTraits<formation_msgs_Mission>::DefaultQos(),
                  .reader_qos = tp::qos::MissionReader(),
                  .batch = 8,
                  .check = tp::CheckMission}),
        output(participant, tp::qos::RobotOutput(options.node.lease()),
               tp::qos::RobotOutput(options.node.lease())),
        failure(participant, tp::TopicTraits<formation_msgs_RobotFailure>::DefaultQos(),
                tp::qos::RobotFailure()),
        shutdown_guard(participant),
        waitset(participant),
        presence(participant, tp::Barrier::RobotNodeName(options.robot_id) + "/present",
                 "robot_present", options.robot_id),
        barrier(participant, tp::Barrier::RobotNodeName(options.robot_id), "robot",
                options.robot_id) {
    if (!relay) {
      outputs.emplace(participant, rejections, nodes::topic_rules::kRobotOutputAtPeer,
                      nodes::Inbound<formation_msgs_RobotOutput>::Params{
                          .topic_qos = tp::qos::RobotOutput(options.node.lease()),
                          .reader_qos = tp::qos::RobotOutputReader(options.node.lease()),
                          .batch = 64,
                          .check = tp::RobotOutputCheck(scenario, /*finite=*/false)});
    }
    barrier.SetRejectionLog(&rejections);
    barrier.AllowRebind(std::string(tp::kPlannerNode));  // a restarted planner is a new participant
  }

  /// Ticks: denied writers only (WriterFilter, topic_rules): the listener
  /// takes each tick as it is delivered and checks it then, so an invalid
  /// tick holds one of the history's qos::kHostileDepth places only until
  /// that take; a content filter would deserialize every tick twice.
  nodes::Inbound<formation_msgs_WorldTick> ticks;
  std::optional<nodes::Inbound<formation_msgs_RobotOutput>> outputs;  ///< direct only
  nodes::Inbound<formation_msgs_ObstacleSet> obstacles;
  nodes::Inbound<formation_msgs_Mission> missions;
  nodes::Outbound<formation_msgs_RobotOutput> output;
  nodes::Outbound<formation_msgs_RobotFailure> failure;  ///< a failed on-board step, for the world
  dds::GuardCondition shutdown_guard;
  dds::WaitSet waitset;
  tp::Barrier presence;  ///< "robot_<id>/present": this process exists
  tp::Barrier barrier;   ///< "robot_<id>": matched with the world and every peer
};

/// What the node thread's watch (Watchdog) goes by.
struct WatchState {
  bool tick_writer_seen = false;        ///< a live tick writer was matched at least once
  Clock::time_point no_writer_since{};  ///< since when no tick writer is alive (zero: there is one)
  bool world_gone = false;              ///< the world's tick instance went not alive
  Clock::time_point progress_at{};      ///< when the robot last answered a tick
  Clock::time_point last_repeat{};      ///< when it last repeated its outputs
  Clock::time_point heard_at{};         ///< when the last tick or output was taken
};

class RobotNode {
 public:
  RobotNode(const Scenario& scenario, const RobotOptions& options,
            const dds::Participant& participant, tp::RejectionLog& rejections)
      : scenario_(scenario),
        options_(options),
        spec_(SpecOf(scenario, options)),
        rejections_(rejections),
        exchange_(scenario, options.robot_id, options.realtime),
        dds_(participant, rejections, scenario, options, exchange_.relay()),
        tick_check_(tp::WorldTickCheck(scenario, /*finite=*/false)),
        loop_(participant) {
    dds_.waitset.Attach(dds_.ticks.condition(), kTickTag);
    if (dds_.outputs) dds_.waitset.Attach(dds_.outputs->condition(), kOutputTag);
    dds_.waitset.Attach(dds_.missions.condition(), kSetupTag);
    dds_.waitset.Attach(dds_.obstacles.condition(), kObstacleTag);
    dds_.waitset.Attach(dds_.shutdown_guard, kShutdownTag);
  }

  dds::GuardCondition& shutdown_guard() { return dds_.shutdown_guard; }

  int Run(const runtime::ShutdownSignals& signals) {
    signals_ = &signals;
    // Stage 0: on the domain (the world names the robots that are not, if the
    // start-up fails).
    dds_.presence.Announce();
    // Stage 1: the mission and the environment (TRANSIENT_LOCAL).
    ReceiveSetup();
    // Stage 2: matched with the world and every peer, then ready.
    StartUp();
    // Stage 3: answer every tick.
    try {
      Loop();
    } catch (...) {
      spdlog::info("rejected samples: {}", rejections_.Summary());
      throw;
    }
    dds_.output.writer().WaitForAcks(std::chrono::seconds(2));
    spdlog::info("rejected samples: {}", rejections_.Summary());
    return 0;
  }

 private:
  void ThrowIfInterrupted() const {
    if (signals_->Requested()) throw runtime::Interrupted();
  }

  void ReceiveSetup() {
    // Candidates by the participant that wrote them; used once that
    // participant is known to be the planner (world): it announces itself on
    // the ready topic, possibly after its TRANSIENT_LOCAL sample arrived.
    std::map<tp::ParticipantKey,
             std::pair<formation_msgs_Mission, std::vector<formation_msgs_Waypoint>>>
        missions;
    std::map<tp::ParticipantKey, std::vector<Obstacle>> obstacle_sets;
    std::optional<formation_msgs_Mission> mission_msg;
    bool have_obstacles = false;
    OnboardModel model = scenario_.Onboard();  // own configuration; mission and obstacles: DDS
    CentreState centre;
    const Clock::time_point give_up = Clock::now() + options_.node.startup_timeout();
    dds_attach_t triggered[8];
    constexpr std::size_t kMaxCandidates = 16;  // bounded: one per writing participant
    while (!mission_msg || !have_obstacles) {
      ThrowIfInterrupted();
      dds_.barrier.Poll();
      dds_.missions.reader().Take(
          [&](const formation_msgs_Mission& m, const dds_sample_info_t& info) {
            if (!info.valid_data) return;
            if (dds_.missions.admission().RefuseContent(tp::CheckMission(m), Source::kOwner))
              return;
            const auto key = dds_.missions.Lookup(info.publication_handle);
            if (!key || (missions.size() >= kMaxCandidates && !missions.count(*key))) return;
            auto& c = missions[*key];
            c.first = m;
            c.second.assign(m.waypoints._buffer, m.waypoints._buffer + m.waypoints._length);
            c.first.waypoints._buffer = nullptr;  // points into c.second when used
          });
      dds_.obstacles.reader().Take([&](const formation_msgs_ObstacleSet& set,
                                       const dds_sample_info_t& info) {
        if (!info.valid_data) return;
        if (dds_.obstacles.admission().RefuseContent(tp::CheckObstacleSet(set), Source::kOwner)) {
          return;
        }
        const auto key = dds_.obstacles.Lookup(info.publication_handle);
        if (!key || (obstacle_sets.size() >= kMaxCandidates && !obstacle_sets.count(*key))) return;
        obstacle_sets[*key] = tp::ObstaclesFromMessage(set);
      });
      if (const auto planner = dds_.barrier.Owner("planner"); planner && !mission_msg) {
        if (auto it = missions.find(*planner); it != missions.end()) {
          formation_msgs_Mission m = it->second.first;
          m.waypoints._buffer = it->second.second.data();
          tp::ApplyMission(m, model.navigation, centre);
          mission_msg = m;
        }
      }
      if (const auto world = dds_.barrier.Owner("world"); world && !have_obstacles) {
        if (auto it = obstacle_sets.find(*world); it != obstacle_sets.end()) {
          model.navigation.obstacles = it->second;
          have_obstacles = true;
        }
      }
      if (Clock::now() > give_up) {
        // Say who announced the name and who wrote: tells an absent node
        // from one whose samples come from another participant.
        const char* node = !mission_msg ? "planner" : "world";
        const auto owner = dds_.barrier.Owner(node);
        std::string writers;
        for (const auto& key : !mission_msg ? Keys(missions) : Keys(obstacle_sets)) {
          writers += (writers.empty() ? "" : ", ") + tp::FormatKey(key);
        }
        const std::string within =
            " within " + std::to_string(options_.node.startup_timeout_s) + " s";
        if (mission_msg && !owner) {
          // The world announces "world" once every robot is matched: until
          // then its obstacles are not taken. Say whom it waits for.
          throw std::runtime_error(
              "start-up: no obstacles" + within + ": " + WorldStartView() +
              " (valid obstacle samples from: " + (writers.empty() ? "nobody" : writers) + ")");
        }
        throw std::runtime_error(
            std::string("start-up: no ") +
            (!mission_msg ? "mission from planner_node" : "obstacles from world_node") + within +
            " ('" + node + "' announced by " +
            (owner ? tp::FormatKey(*owner) : std::string("nobody")) +
            "; valid samples from: " + (writers.empty() ? "nobody" : writers) + ")");
      }
      dds_.waitset.Wait(triggered, timing::kSetupPoll);
    }
    for (const auto& [key, c] : missions) {
      if (key != *dds_.barrier.Owner("planner")) dds_.missions.admission().Reject(tp::kImpostor);
    }
    for (const auto& [key, o] : obstacle_sets) {
      if (key != *dds_.barrier.Owner("world")) dds_.obstacles.admission().Reject(tp::kImpostor);
    }
    dds_.waitset.Detach(dds_.missions.condition());
    dds_.waitset.Detach(dds_.obstacles.condition());
    // The planner may die later: the robot keeps this mission. Later
    // missions are taken (and outsiders' counted) but not applied.
    software_.emplace(scenario_, spec_, std::move(model), centre);
  }

  /// The output reader ignores this participant's own writer
  /// (qos::RobotOutputReader): the writer needs the world and every peer,
  /// the reader every peer. Relay: the writer needs the world only, and
  /// there is no reader. Waits in short slices, to answer a signal.
  void StartUp() {
    const auto n_peers = static_cast<uint32_t>(exchange_.PeerIds().size());
    const uint32_t n_readers = exchange_.relay() ? 1 : n_peers + 1;
    const Clock::time_point give_up = Clock::now() + options_.node.startup_timeout();
    const auto matched = [&](const auto& endpoint, uint32_t count) {
      while (!endpoint.WaitForMatched(count, timing::kStartupSlice)) {
        ThrowIfInterrupted();
        if (Clock::now() > give_up) return false;
      }
      return true;
    };
    // The world's tick writer, from the participant that announced "world"
    // (a matched writer of anyone else does not count).
    while (!WorldTickMatched()) {
      ThrowIfInterrupted();
      if (Clock::now() > give_up) throw std::runtime_error("start-up: no world_node on the domain");
      std::this_thread::sleep_for(timing::kStartupPoll);
    }
    if (!matched(dds_.output.writer(), n_readers) ||
        (dds_.outputs && !matched(dds_.outputs->reader(), n_peers))) {
      if (!dds_.outputs) {
        throw std::runtime_error("start-up: the world's output reader not matched within " +
                                 std::to_string(options_.node.startup_timeout_s) + " s");
      }
      // Counted at once: peers that time out too leave and unmatch.
      const uint32_t peers_matched = dds_.outputs->reader().MatchedCount();
      throw std::runtime_error("start-up: matched " + std::to_string(peers_matched) + " of " +
                               std::to_string(n_peers) + " peer robots within " +
                               std::to_string(options_.node.startup_timeout_s) + " s");
    }
    // The counts above would include an outsider's endpoints: check by the
    // participants that announced themselves as the world and as each peer.
    for (std::vector<std::string> missing; !(missing = UnmatchedPeers()).empty();) {
      ThrowIfInterrupted();
      if (Clock::now() > give_up) {
        throw std::runtime_error(
            "start-up: not matched with " + tp::Barrier::FormatMissing(missing).substr(9) +
            " (by participant) within " + std::to_string(options_.node.startup_timeout_s) + " s");
      }
      std::this_thread::sleep_for(timing::kStartupPoll);
    }
    dds_.barrier.Announce();
    spdlog::info("ready: {} peers, {} obstacles, {} samples, exchange {}", n_peers,
                 software_->model().navigation.obstacles.size(), scenario_.StepCount(),
                 io::ExchangeName(scenario_.network.exchange));
  }

  /// Who wrote a sample of `in` for the instance of `node`.
  template <class T>
  Source SourceOf(nodes::Inbound<T>& in, const dds_sample_info_t& info, const std::string& node) {
    const auto key = in.Lookup(info.publication_handle);
    if (!key) return Source::kGone;
    auto owner = dds_.barrier.Owner(node);
    if (!owner) {
      dds_.barrier.Poll();
      owner = dds_.barrier.Owner(node);
    }
    return nodes::Classify(key, owner);
  }

  void DrainOutputs() {
    if (!dds_.outputs) return;  // relay
    const long long k = exchange_.last_tick();
    dds_.outputs->reader().Take([&](const formation_msgs_RobotOutput& out,
                                    const dds_sample_info_t& info) {
      watch_.heard_at = Clock::now();
      if (!exchange_.IsPeer(out.robot_id)) {
        if (out.robot_id != options_.robot_id) dds_.outputs->admission().Reject(tp::kUnknownRobot);
        return;
      }
      const Source from = SourceOf(*dds_.outputs, info, tp::Barrier::RobotNodeName(out.robot_id));
      if (!info.valid_data) {  // a peer left; the world's tick says so too, from the next tick
        const Verdict v =
            dds_.outputs->admission().Disposal(from, info.publication_handle, dds::IsAlive(info));
        if (v == Verdict::kOwnerGone) exchange_.PeerGone(out.robot_id);
        return;
      }
      // A peer's own non-finite output: it diverged, and this robot steps on
      // it as the simulator does (the world stops the run when it records
      // the diverged state). From anyone else: rejected.
      if (dds_.outputs->admission().RefuseContent(tp::CheckRobotOutput(out), from)) return;
      // A peer at tick k publishes k-1 (repeats: k-2) .. k+1.
      if (dds_.outputs->admission().Data(from, info.publication_handle, out.step, k - 1, k + 1) ==
          Verdict::kAccept) {
        exchange_.StorePeerOutput(out);
      }
    });
  }

  /// Takes later missions and obstacle sets: the robot keeps the ones it
  /// started with; an outsider's are counted and its writer dropped.
  void DrainSetup() {
    dds_.missions.reader().Take([&](const formation_msgs_Mission&, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      // Not denied at the filter: a restarted planner writes from a new
      // participant that owns the name only once the old one has left.
      dds_.missions.admission().Data(SourceOf(dds_.missions, info, "planner"),
                                     info.publication_handle, 0, 0, 0);
    });
    dds_.obstacles.reader().Take(
        [&](const formation_msgs_ObstacleSet&, const dds_sample_info_t& info) {
          if (!info.valid_data) return;
          dds_.obstacles.admission().Data(SourceOf(dds_.obstacles, info, "world"),
                                          info.publication_handle, 0, 0, 0);
        });
  }

  /// The world and the peers whose participant is not matched with this
  /// robot's output writer (world, peers) and reader (peers) yet. Peers are
  /// known by their "robot_<id>/present" announcement, made before setup.
  /// Relay: the world only.
  std::vector<std::string> UnmatchedPeers() {
    dds_.presence.Poll();
    const auto readers = tp::WriterDirectory::MatchedSubscribers(dds_.output.writer().Handle());
    std::vector<std::string> missing;
    const auto world = dds_.barrier.Owner("world");
    if (!world || !readers.count(*world)) missing.push_back("world");
    if (!dds_.outputs) return missing;
    const auto writers = tp::WriterDirectory::MatchedParticipants(dds_.outputs->reader().Handle());
    for (int id : exchange_.PeerIds()) {
      const std::string name = tp::Barrier::RobotNodeName(id);
      const auto key = dds_.presence.Owner(name + "/present");
      if (!key || !readers.count(*key) || !writers.count(*key)) missing.push_back(name);
    }
    return missing;
  }

  /// The world's start as seen from this robot, for a start-up message:
  /// whether world_node is on the domain ("world/present", announced first)
  /// and, if it has not started, whom its start waits for: the planner and
  /// every robot, of which those not on the domain from here are named
  /// (a peer that left too). Nothing blames the world while it is up.
  std::string WorldStartView() {
    dds_.barrier.Poll();
    std::vector<std::string> names{"planner"};
    int peers_seen = 0;
    for (int id : exchange_.PeerIds()) {
      names.push_back(tp::Barrier::RobotNodeName(id));
      if (dds_.barrier.Present(names.back())) ++peers_seen;
    }
    // A relay run's robots may announce themselves to the world and the
    // planner only (discovery hub): then no peer is seen from here.
    const bool blind = exchange_.relay() && peers_seen == 0;
    if (blind) names.resize(1);
    std::string waits = tp::Barrier::FormatMissing(dds_.barrier.NotPresent(names));
    if (waits.empty()) {
      waits = blind ? "its log names them (this robot does not see its peers in a relay run)"
                    : "every one of them is on the domain as seen from here (its log names who "
                      "is not matched)";
    } else {
      waits = waits.substr(9) + (blind ? "; this robot does not see its peers in a relay run" : "");
    }
    if (dds_.barrier.Present("world")) {
      return "world_node is on the domain, waiting for the planner and every robot before it "
             "starts: " +
             waits;
    }
    if (dds_.barrier.Departed("world") || dds_.barrier.Departed("world/present")) {
      return "world_node left without starting (its start-up waited for the planner and every "
             "robot: " +
             waits + ")";
    }
    return "world_node is not on the domain (no announcement of 'world/present' seen here)";
  }

  bool WorldTickMatched() {
    dds_.barrier.Poll();
    const auto world = dds_.barrier.Owner("world");
    return world &&
           tp::WriterDirectory::MatchedParticipants(dds_.ticks.reader().Handle()).count(*world) > 0;
  }

  /// Repeats the last two outputs: a peer or the world whose copy was pushed
  /// out of its history by an outsider's burst gets it again (both ignore
  /// repeats of what they hold).
  void RepeatOutputs() {
    for (const auto& o : last_outputs_) {
      if (o.step >= 0) dds_.output.writer().Write(o);
    }
  }

  // --- The run. Samples are handled where they arrive: a DataListener on
  // the tick and output readers pumps on Cyclone's receive thread. This
  // thread only watches: signals, a lost world, a silent peer, repeats
  // (runtime::ListenerLoop, whose lock guards the run's state).

  void Loop() {
    dds_.waitset.Detach(dds_.ticks.condition());  // samples wake the listeners, not this thread
    if (dds_.outputs) dds_.waitset.Detach(dds_.outputs->condition());
    dds_.waitset.Attach(loop_.wake(), kWakeTag);
    watch_.progress_at = watch_.last_repeat = Clock::now();
    // A tick (once per step) takes the ticks and the outputs, a peer's
    // output (N - 1 per step) only the outputs: the fewest takes per step.
    // The setup topics and the announcements are taken by this thread's
    // watch (every timing::kWatchPeriod): nothing of a step depends on them.
    const dds::DataListener on_tick(dds_.ticks.reader().Handle(), [this] {
      loop_.FromListener([this] {
        TakeTicks();
        DrainOutputs();
        TryStep();
      });
    });
    std::optional<dds::DataListener> on_output;
    if (dds_.outputs) {
      on_output.emplace(dds_.outputs->reader().Handle(), [this] {
        loop_.FromListener([this] {
          DrainOutputs();
          TryStep();
        });
      });
    }
    loop_.Run(dds_.waitset, [this] {
      Pump();  // what arrived before the listeners, and the setup topics
      if (loop_.ended()) return;
      Watchdog();
      ThrowIfInterrupted();
    });
  }

  /// Takes every pending sample and answers the tick once its exchange is in.
  void Pump() {
    TakeTicks();
    DrainOutputs();
    DrainSetup();
    dds_.barrier.Poll();  // counts announcements under names already bound
    TryStep();
  }

  /// The newest valid tick of the world beyond the last one accepted.
  void TakeTicks() {
    dds_.ticks.reader().Take([&](const formation_msgs_WorldTick& t, const dds_sample_info_t& info) {
      watch_.heard_at = Clock::now();
      const Source from = SourceOf(dds_.ticks, info, "world");
      if (!info.valid_data) {
        if (dds_.ticks.admission().Disposal(from, info.publication_handle, dds::IsAlive(info)) ==
            Verdict::kOwnerGone) {
          watch_.world_gone = true;
        }
        return;
      }
      // Non-finite values only in the world's own tick: a diverged robot's
      // state, relayed (or its pose) as the simulator passes it on; the
      // world stops the run when it records it. From anyone else: rejected.
      // The structure first (refused from anyone), then the values.
      if (dds_.ticks.admission().RefuseContent(tick_check_(t), Source::kOther) ||
          dds_.ticks.admission().RefuseContent(tp::CheckWorldTick(t), from)) {
        return;
      }
      // Bound before the barrier: only an outsider (or a writer gone).
      const long long last = exchange_.last_tick();
      const Verdict v = dds_.ticks.admission().Data(from, info.publication_handle, t.step, last + 1,
                                                    options_.realtime ? LLONG_MAX : last + 1);
      if (v == Verdict::kAccept) exchange_.OfferTick(t);
      // The world's repeat of the tick this robot answered: it is alive and
      // waits (for a peer, or held by the live view's pause), not lost.
      if (v == Verdict::kAccept && from == Source::kOwner && t.step == last &&
          !exchange_.accepted()) {
        watch_.progress_at = watch_.heard_at;
      }
    });
  }

  /// Accepts a pending tick and, once every active peer's output of the
  /// previous step is in (lockstep), runs the on-board step and publishes.
  void TryStep() {
    // Stage 1: membership and own pose from the tick.
    if (exchange_.TakePending(Clock::now()) == nodes::RobotExchange::Start::kLeave) {
      spdlog::info("inactive in tick {}: leaving the formation", exchange_.pending_step());
      formation_msgs_RobotOutput key{};
      key.robot_id = options_.robot_id;
      dds_.output.writer().Dispose(key);
      loop_.End();
      return;
    }
    if (!exchange_.accepted()) return;
    // Stage 2: the exchange of sample k (more to come: Watchdog times out).
    if (!exchange_.Exchange(software_->Published(), team_)) return;
    // Stage 3: the on-board step, exactly as the simulator runs it.
    const long long k = exchange_.last_tick();
    formation_msgs_RobotOutput out{};
    try {
      out = software_->Step(k, exchange_.SelfPose(), team_);
    } catch (const std::exception& e) {
      ReportFailure(k, e.what());
      throw;  // logged with the reason; the robot exits 1
    }
    // Stage 4: publish (not delivered to this participant's own reader).
    dds_.output.writer().Write(out);
    last_outputs_[0] = last_outputs_[1];
    last_outputs_[1] = out;
    exchange_.Answered();
    watch_.progress_at = Clock::now();
    if (k + 1 >= scenario_.StepCount()) {
      spdlog::info("answered the last sample ({}); {} rejected samples, {} stale peer states", k,
                   rejections_.Total(), exchange_.stale_peers());
      loop_.End();
    }
  }

  /// A failed on-board step (a user's law raised or returned no force):
  /// tells the world why, and waits until it has the sample, so that the
  /// world ends the run failed with this reason instead of losing the robot.
  void ReportFailure(long long step, const std::string& reason) {
    formation_msgs_RobotFailure failure{};
    failure.robot_id = options_.robot_id;
    failure.step = step;
    constexpr std::size_t kMax = sizeof(failure.reason) - 1;
    std::string text = reason;
    if (text.size() > kMax) {  // keep the start (who, where) and the end (the exception)
      const std::string cut = "\n[...]\n";
      text = reason.substr(0, kMax / 4) + cut +
             reason.substr(reason.size() - (kMax - kMax / 4 - cut.size()));
    }
    std::copy(text.begin(), text.end(), failure.reason);
    failure.reason[text.size()] = '\0';
    dds_.failure.writer().Write(failure);
    if (!dds_.failure.writer().WaitForAcks(std::chrono::seconds(2))) {
      spdlog::warn("the world did not acknowledge this robot's failure within 2 s");
    }
  }

  /// The node thread's checks, every watch period or when woken: a lost
  /// world, a silent peer, and the repeat of the last outputs when nothing moves.
  void Watchdog() {
    const Clock::time_point now = Clock::now();
    const auto give_up = timing::kSilentLeases * options_.node.lease();
    // Ready, but no tick yet: the world's start waits for someone (or the
    // world gave up its start-up): say whom, not that the world is lost.
    const bool started = exchange_.last_tick() >= 0 || exchange_.pending_step() >= 0;
    const auto lost = [&] {
      if (!started) throw std::runtime_error("start-up: ready, but no tick 0: " + WorldStartView());
      throw WorldLost();
    };
    if (watch_.world_gone) lost();
    // No live tick writer: the world is gone only once a writer was seen
    // (right after start-up the count can still be 0) and the count has
    // stayed 0 for a lease (a robot resumed after SIGSTOP sees its
    // liveliness timers fire before the queued ticks are read).
    if (dds_.ticks.reader().AliveWriterCount() > 0) {
      watch_.tick_writer_seen = true;
      watch_.no_writer_since = Clock::time_point{};
    } else if (watch_.tick_writer_seen) {
      if (watch_.no_writer_since == Clock::time_point{}) watch_.no_writer_since = now;
      if (now - watch_.no_writer_since >= options_.node.lease()) lost();
    }
    const long long k = exchange_.last_tick();
    if (exchange_.accepted() && now - exchange_.accepted_at() > give_up) {
      throw std::runtime_error("sample " + std::to_string(k) + ": no output of robot " +
                               exchange_.SilentPeer() + " for step " + std::to_string(k - 1));
    }
    if (!exchange_.accepted() && now - watch_.progress_at > give_up) lost();
    // Nothing arrived and nothing moved for a while: a peer or the world
    // whose copy was pushed out of its history by an outsider's burst gets
    // it again (timing::kRepeatAfter).
    if (now - std::max({watch_.progress_at, watch_.heard_at, watch_.last_repeat}) >=
        timing::kRepeatAfter) {
      RepeatOutputs();
      watch_.last_repeat = now;
    }
  }

  const Scenario& scenario_;
  const RobotOptions& options_;
  const RobotSpec& spec_;
  const runtime::ShutdownSignals* signals_ = nullptr;
  tp::RejectionLog& rejections_;
  nodes::RobotExchange exchange_;
  std::optional<nodes::RobotSoftware> software_;  ///< once the mission and obstacles are in
  RobotEndpoints dds_;
  /// Content check of a tick's structure, relayed states included, when it
  /// is taken (values: CheckWorldTick, by RefusesContent).
  std::function<tp::ContentVerdict(const formation_msgs_WorldTick&)> tick_check_;
  runtime::ListenerLoop loop_;  ///< the run: its lock guards the run's state
  WatchState watch_;
  /// The last two outputs written (step -1: none yet), for RepeatOutputs.
  std::array<formation_msgs_RobotOutput, 2> last_outputs_ = [] {
    std::array<formation_msgs_RobotOutput, 2> a{};
    a[0].step = a[1].step = -1;
    return a;
  }();
  std::vector<PeerState> team_;
};

}  // namespace

int RunRobot(const Scenario& scenario, const RobotOptions& options,
             runtime::ShutdownSignals& signals) {
  const dds::Participant participant(options.node.domain);
  tp::RejectionLog rejections;
  RobotNode node(scenario, options, participant, rejections);
  const runtime::ScopedWatch watch(signals, node.shutdown_guard());
  return node.Run(signals);
}

}  // namespace formation::robot
