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
#include "formation_nodes/robot_exchange.hpp"
#include "formation_transport/convert.hpp"
#include "formation_transport/transport.hpp"

namespace formation::robot {
namespace {

namespace tp = formation::transport;
namespace timing = formation::transport::timing;
using Clock = std::chrono::steady_clock;
using nodes::Source;
using nodes::Verdict;

template <class Map>
std::vector<typename Map::key_type> Keys(const Map& map) {
  std::vector<typename Map::key_type> keys;
  for (const auto& entry : map) keys.push_back(entry.first);
  return keys;
}

const std::string kTick(tp::kWorldTickTopic), kOutput(tp::kRobotOutputTopic),
    kObstacles(tp::kObstaclesTopic), kMission(tp::kMissionTopic);

/// A peer's outputs and a dispose of a peer's instance are taken from a
/// writer that cannot be checked any more (it left since): the robot keeps
/// what it has. The world's ticks and the setup topics only from the owner.
constexpr nodes::AdmissionRules kPeerRules{.unbound = Verdict::kAccept, .gone = Verdict::kAccept};
constexpr nodes::AdmissionRules kOwnerOnly{.unbound = Verdict::kIgnore, .gone = Verdict::kIgnore};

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

class RobotNode {
 public:
  RobotNode(const Scenario& scenario, const RobotOptions& options)
      : scenario_(scenario),
        options_(options),
        spec_(SpecOf(scenario, options)),
        exchange_(scenario, options.robot_id, options.realtime),
        participant_(options.node.domain),
        tick_check_(tp::WorldTickCheck(scenario, /*finite=*/false)),
        tick_filter_(kTick, rejections_),
        output_filter_(kOutput, rejections_, tp::RobotOutputCheck(scenario, /*finite=*/false)),
        obstacle_filter_(kObstacles, rejections_, tp::CheckObstacleSet),
        mission_filter_(kMission, rejections_, tp::CheckMission),
        tick_admission_(kTick, rejections_, kOwnerOnly),
        output_admission_(kOutput, rejections_, kPeerRules),
        obstacle_admission_(kObstacles, rejections_, kOwnerOnly),
        mission_admission_(kMission, rejections_, kOwnerOnly),
        tick_topic_(tp::Filtered(tp::MakeTopic<formation_msgs_WorldTick>(
                                     participant_, tp::qos::WorldTick(options.node.lease())),
                                 tick_filter_)),
        output_topic_(tp::MakeTopic<formation_msgs_RobotOutput>(
            participant_, tp::qos::RobotOutput(options.node.lease()))),
        output_read_topic_(
            tp::Filtered(tp::MakeTopic<formation_msgs_RobotOutput>(
                             participant_, tp::qos::RobotOutput(options.node.lease())),
                         output_filter_)),
        obstacle_topic_(tp::Filtered(tp::MakeTopic<formation_msgs_ObstacleSet>(participant_),
                                     obstacle_filter_)),
        mission_topic_(
            tp::Filtered(tp::MakeTopic<formation_msgs_Mission>(participant_), mission_filter_)),
        tick_reader_(participant_, tick_topic_, tp::qos::WorldTickReader(options.node.lease()), 16),
        output_writer_(participant_, output_topic_, tp::qos::RobotOutput(options.node.lease())),
        failure_topic_(tp::MakeTopic<formation_msgs_RobotFailure>(participant_)),
        failure_writer_(participant_, failure_topic_, tp::qos::RobotFailure()),
        obstacle_reader_(participant_, obstacle_topic_, tp::qos::ObstacleSetReader(), 8),
        mission_reader_(participant_, mission_topic_, tp::qos::MissionReader(), 8),
        tick_condition_(tick_reader_),
        setup_condition_(mission_reader_),
        obstacle_condition_(obstacle_reader_),
        shutdown_guard_(participant_),
        wake_(participant_),
        waitset_(participant_),
        presence_(participant_, tp::Barrier::RobotNodeName(options.robot_id) + "/present",
                  "robot_present", options.robot_id),
        barrier_(participant_, tp::Barrier::RobotNodeName(options.robot_id), "robot",
                 options.robot_id),
        loop_(wake_) {
    waitset_.Attach(tick_condition_, 1);
    if (!exchange_.relay()) {  // relay: the peers' states come in the tick
      output_reader_.emplace(participant_, output_read_topic_,
                             tp::qos::RobotOutputReader(options.node.lease()), 64);
      output_condition_.emplace(*output_reader_);
      waitset_.Attach(*output_condition_, 2);
    }
    waitset_.Attach(setup_condition_, 3);
    waitset_.Attach(obstacle_condition_, 4);
    waitset_.Attach(shutdown_guard_, 5);
    barrier_.SetRejectionLog(&rejections_);
    barrier_.AllowRebind("planner");  // a restarted planner is a new participant
  }

  tp::GuardCondition& shutdown_guard() { return shutdown_guard_; }

  int Run(const tp::ShutdownSignals& signals) {
    signals_ = &signals;
    // Stage 0: on the domain (the world names the robots that are not, if the
    // start-up fails).
    presence_.Announce();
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
    output_writer_.WaitForAcks(std::chrono::seconds(2));
    spdlog::info("rejected samples: {}", rejections_.Summary());
    return 0;
  }

 private:
  void ThrowIfInterrupted() const {
    if (signals_->Requested()) throw tp::Interrupted();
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
      barrier_.Poll();
      mission_reader_.Take([&](const formation_msgs_Mission& m, const dds_sample_info_t& info) {
        if (!info.valid_data) return;
        if (const std::string why = tp::CheckMission(m); !why.empty()) {
          mission_admission_.Reject(why);
          return;
        }
        const auto key = directory_.Lookup(mission_reader_.Handle(), info.publication_handle);
        if (!key || (missions.size() >= kMaxCandidates && !missions.count(*key))) return;
        auto& c = missions[*key];
        c.first = m;
        c.second.assign(m.waypoints._buffer, m.waypoints._buffer + m.waypoints._length);
        c.first.waypoints._buffer = nullptr;  // points into c.second when used
      });
      obstacle_reader_.Take(
          [&](const formation_msgs_ObstacleSet& set, const dds_sample_info_t& info) {
            if (!info.valid_data) return;
            if (const std::string why = tp::CheckObstacleSet(set); !why.empty()) {
              obstacle_admission_.Reject(why);
              return;
            }
            const auto key = directory_.Lookup(obstacle_reader_.Handle(), info.publication_handle);
            if (!key || (obstacle_sets.size() >= kMaxCandidates && !obstacle_sets.count(*key)))
              return;
            obstacle_sets[*key] = tp::ObstaclesFromMessage(set);
          });
      if (const auto planner = barrier_.Owner("planner"); planner && !mission_msg) {
        if (auto it = missions.find(*planner); it != missions.end()) {
          formation_msgs_Mission m = it->second.first;
          m.waypoints._buffer = it->second.second.data();
          tp::ApplyMission(m, model.navigation, centre);
          mission_msg = m;
        }
      }
      if (const auto world = barrier_.Owner("world"); world && !have_obstacles) {
        if (auto it = obstacle_sets.find(*world); it != obstacle_sets.end()) {
          model.navigation.obstacles = it->second;
          have_obstacles = true;
        }
      }
      if (Clock::now() > give_up) {
        // Say who announced the name and who wrote: tells an absent node
        // from one whose samples come from another participant.
        const char* node = !mission_msg ? "planner" : "world";
        const auto owner = barrier_.Owner(node);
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
      waitset_.Wait(triggered, timing::kSetupPoll);
    }
    for (const auto& [key, c] : missions) {
      if (key != *barrier_.Owner("planner")) mission_admission_.Reject(tp::kImpostor);
    }
    for (const auto& [key, o] : obstacle_sets) {
      if (key != *barrier_.Owner("world")) obstacle_admission_.Reject(tp::kImpostor);
    }
    waitset_.Detach(setup_condition_);
    waitset_.Detach(obstacle_condition_);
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
    if (!matched(output_writer_, n_readers) ||
        (output_reader_ && !matched(*output_reader_, n_peers))) {
      if (!output_reader_) {
        throw std::runtime_error("start-up: the world's output reader not matched within " +
                                 std::to_string(options_.node.startup_timeout_s) + " s");
      }
      // Counted at once: peers that time out too leave and unmatch.
      const uint32_t peers_matched = output_reader_->MatchedCount();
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
    barrier_.Announce();
    spdlog::info("ready: {} peers, {} obstacles, {} samples, exchange {}", n_peers,
                 software_->model().navigation.obstacles.size(), scenario_.StepCount(),
                 io::ExchangeName(scenario_.network.exchange));
  }

  /// Who wrote a sample of `reader` for the instance of `node`.
  Source SourceOf(dds_entity_t reader, const dds_sample_info_t& info, const std::string& node) {
    const auto key = directory_.Lookup(reader, info.publication_handle);
    if (!key) return Source::kGone;
    auto owner = barrier_.Owner(node);
    if (!owner) {
      barrier_.Poll();
      owner = barrier_.Owner(node);
    }
    return nodes::Classify(key, owner);
  }

  void DrainOutputs() {
    if (!output_reader_) return;  // relay
    const long long k = exchange_.last_tick();
    output_reader_->Take([&](const formation_msgs_RobotOutput& out, const dds_sample_info_t& info) {
      heard_at_ = Clock::now();
      if (!exchange_.IsPeer(out.robot_id)) {
        if (out.robot_id != options_.robot_id) output_admission_.Reject(tp::kUnknownRobot);
        return;
      }
      const Source from =
          SourceOf(output_reader_->Handle(), info, tp::Barrier::RobotNodeName(out.robot_id));
      if (!info.valid_data) {  // a peer left; the world's tick says so too, from the next tick
        const Verdict v = output_admission_.Disposal(from, tp::IsAlive(info));
        if (v == Verdict::kRejectDeny) output_filter_.Deny(info.publication_handle);
        if (v == Verdict::kOwnerGone) exchange_.PeerGone(out.robot_id);
        return;
      }
      // A peer's own non-finite output: it diverged, and this robot steps on
      // it as the simulator does (the world stops the run when it records
      // the diverged state). From anyone else: rejected.
      if (const std::string why = tp::CheckRobotOutput(out); nodes::RefusesContent(why, from)) {
        output_admission_.Reject(why);
        return;
      }
      // A peer at tick k publishes k-1 (repeats: k-2) .. k+1.
      const Verdict v = output_admission_.Data(from, out.step, k - 1, k + 1);
      if (v == Verdict::kRejectDeny) output_filter_.Deny(info.publication_handle);
      if (v == Verdict::kAccept) exchange_.StorePeerOutput(out);
    });
  }

  /// Takes later missions and obstacle sets: the robot keeps the ones it
  /// started with; an outsider's are counted and its writer dropped.
  void DrainSetup() {
    mission_reader_.Take([&](const formation_msgs_Mission&, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      // Not denied at the filter: a restarted planner writes from a new
      // participant that owns the name only once the old one has left.
      mission_admission_.Data(SourceOf(mission_reader_.Handle(), info, "planner"), 0, 0, 0);
    });
    obstacle_reader_.Take([&](const formation_msgs_ObstacleSet&, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (obstacle_admission_.Data(SourceOf(obstacle_reader_.Handle(), info, "world"), 0, 0, 0) ==
          Verdict::kRejectDeny) {
        obstacle_filter_.Deny(info.publication_handle);
      }
    });
  }

  /// The world and the peers whose participant is not matched with this
  /// robot's output writer (world, peers) and reader (peers) yet. Peers are
  /// known by their "robot_<id>/present" announcement, made before setup.
  /// Relay: the world only.
  std::vector<std::string> UnmatchedPeers() {
    presence_.Poll();
    const auto readers = tp::WriterDirectory::MatchedSubscribers(output_writer_.Handle());
    std::vector<std::string> missing;
    const auto world = barrier_.Owner("world");
    if (!world || !readers.count(*world)) missing.push_back("world");
    if (!output_reader_) return missing;
    const auto writers = tp::WriterDirectory::MatchedParticipants(output_reader_->Handle());
    for (int id : exchange_.PeerIds()) {
      const std::string name = tp::Barrier::RobotNodeName(id);
      const auto key = presence_.Owner(name + "/present");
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
    barrier_.Poll();
    std::vector<std::string> names{"planner"};
    int peers_seen = 0;
    for (int id : exchange_.PeerIds()) {
      names.push_back(tp::Barrier::RobotNodeName(id));
      if (barrier_.Present(names.back())) ++peers_seen;
    }
    // A relay run's robots may announce themselves to the world and the
    // planner only (discovery hub): then no peer is seen from here.
    const bool blind = exchange_.relay() && peers_seen == 0;
    if (blind) names.resize(1);
    std::string waits = tp::Barrier::FormatMissing(barrier_.NotPresent(names));
    if (waits.empty()) {
      waits = blind ? "its log names them (this robot does not see its peers in a relay run)"
                    : "every one of them is on the domain as seen from here (its log names who "
                      "is not matched)";
    } else {
      waits = waits.substr(9) + (blind ? "; this robot does not see its peers in a relay run" : "");
    }
    if (barrier_.Present("world")) {
      return "world_node is on the domain, waiting for the planner and every robot before it "
             "starts: " +
             waits;
    }
    if (barrier_.Departed("world") || barrier_.Departed("world/present")) {
      return "world_node left without starting (its start-up waited for the planner and every "
             "robot: " +
             waits + ")";
    }
    return "world_node is not on the domain (no announcement of 'world/present' seen here)";
  }

  bool WorldTickMatched() {
    barrier_.Poll();
    const auto world = barrier_.Owner("world");
    return world &&
           tp::WriterDirectory::MatchedParticipants(tick_reader_.Handle()).count(*world) > 0;
  }

  /// Repeats the last two outputs: a peer or the world whose copy was pushed
  /// out of its history by an outsider's burst gets it again (both ignore
  /// repeats of what they hold).
  void RepeatOutputs() {
    for (const auto& o : last_outputs_) {
      if (o.step >= 0) output_writer_.Write(o);
    }
  }

  // --- The run. Samples are handled where they arrive: a DataListener on
  // the tick and output readers pumps on Cyclone's receive thread. This
  // thread only watches: signals, a lost world, a silent peer, repeats
  // (tp::ListenerLoop, whose lock guards the run's state).

  void Loop() {
    waitset_.Detach(tick_condition_);  // samples wake the listeners, not this thread
    if (output_condition_) waitset_.Detach(*output_condition_);
    waitset_.Attach(wake_, 6);
    progress_at_ = last_repeat_ = Clock::now();
    // A tick (once per step) takes the ticks and the outputs, a peer's
    // output (N - 1 per step) only the outputs: the fewest takes per step.
    // The setup topics and the announcements are taken by this thread's
    // watch (every timing::kWatchPeriod): nothing of a step depends on them.
    const tp::DataListener on_tick(tick_reader_.Handle(), [this] {
      loop_.FromListener([this] {
        TakeTicks();
        DrainOutputs();
        TryStep();
      });
    });
    std::optional<tp::DataListener> on_output;
    if (output_reader_) {
      on_output.emplace(output_reader_->Handle(), [this] {
        loop_.FromListener([this] {
          DrainOutputs();
          TryStep();
        });
      });
    }
    loop_.Run(waitset_, [this] {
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
    barrier_.Poll();  // counts announcements under names already bound
    TryStep();
  }

  /// The newest valid tick of the world beyond the last one accepted.
  void TakeTicks() {
    tick_reader_.Take([&](const formation_msgs_WorldTick& t, const dds_sample_info_t& info) {
      heard_at_ = Clock::now();
      const Source from = SourceOf(tick_reader_.Handle(), info, "world");
      if (!info.valid_data) {
        const Verdict v = tick_admission_.Disposal(from, tp::IsAlive(info));
        if (v == Verdict::kRejectDeny) tick_filter_.Deny(info.publication_handle);
        if (v == Verdict::kOwnerGone) world_gone_ = true;
        return;
      }
      // Non-finite values only in the world's own tick: a diverged robot's
      // state, relayed (or its pose) as the simulator passes it on; the
      // world stops the run when it records it. From anyone else: rejected.
      std::string why = tick_check_(t);
      if (why.empty() && from != Source::kOwner) why = tp::CheckWorldTick(t);
      if (!why.empty()) {
        tick_admission_.Reject(why);
        return;
      }
      // Bound before the barrier: only an outsider (or a writer gone).
      const long long last = exchange_.last_tick();
      const Verdict v =
          tick_admission_.Data(from, t.step, last + 1, options_.realtime ? LLONG_MAX : last + 1);
      if (v == Verdict::kRejectDeny) tick_filter_.Deny(info.publication_handle);
      if (v == Verdict::kAccept) exchange_.OfferTick(t);
      // The world's repeat of the tick this robot answered: it is alive and
      // waits (for a peer, or held by the live view's pause), not lost.
      if (v == Verdict::kAccept && from == Source::kOwner && t.step == last &&
          !exchange_.accepted()) {
        progress_at_ = heard_at_;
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
      output_writer_.Dispose(key);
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
    output_writer_.Write(out);
    last_outputs_[0] = last_outputs_[1];
    last_outputs_[1] = out;
    exchange_.Answered();
    progress_at_ = Clock::now();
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
    failure_writer_.Write(failure);
    if (!failure_writer_.WaitForAcks(std::chrono::seconds(2))) {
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
    if (world_gone_) lost();
    // No live tick writer: the world is gone only once a writer was seen
    // (right after start-up the count can still be 0) and the count has
    // stayed 0 for a lease (a robot resumed after SIGSTOP sees its
    // liveliness timers fire before the queued ticks are read).
    if (tick_reader_.AliveWriterCount() > 0) {
      tick_writer_seen_ = true;
      no_writer_since_ = Clock::time_point{};
    } else if (tick_writer_seen_) {
      if (no_writer_since_ == Clock::time_point{}) no_writer_since_ = now;
      if (now - no_writer_since_ >= options_.node.lease()) lost();
    }
    const long long k = exchange_.last_tick();
    if (exchange_.accepted() && now - exchange_.accepted_at() > give_up) {
      throw std::runtime_error("sample " + std::to_string(k) + ": no output of robot " +
                               exchange_.SilentPeer() + " for step " + std::to_string(k - 1));
    }
    if (!exchange_.accepted() && now - progress_at_ > give_up) lost();
    // Nothing arrived and nothing moved for a while: a peer or the world
    // whose copy was pushed out of its history by an outsider's burst gets
    // it again (timing::kRepeatAfter).
    if (now - std::max({progress_at_, heard_at_, last_repeat_}) >= timing::kRepeatAfter) {
      RepeatOutputs();
      last_repeat_ = now;
    }
  }

  const Scenario& scenario_;
  const RobotOptions& options_;
  const RobotSpec& spec_;
  const tp::ShutdownSignals* signals_ = nullptr;
  nodes::RobotExchange exchange_;
  std::optional<nodes::RobotSoftware> software_;  ///< once the mission and obstacles are in
  tp::Participant participant_;
  tp::RejectionLog rejections_;  // before the filters and the barrier that count into it
  /// Content check of a tick, relayed states included, when it is taken
  /// (values: CheckWorldTick, for ticks not from the world's own writer).
  std::function<std::string(const formation_msgs_WorldTick&)> tick_check_;
  /// Ticks: denied writers only (tp::WriterFilter): the listener takes each
  /// tick as it is delivered and checks it then, so an invalid tick holds
  /// one of the history's qos::kHostileDepth places only until that take; a
  /// content filter would deserialize every tick twice.
  tp::WriterFilter tick_filter_;  // before the topics they are installed on
  tp::SampleFilter<formation_msgs_RobotOutput> output_filter_;
  tp::SampleFilter<formation_msgs_ObstacleSet> obstacle_filter_;
  tp::SampleFilter<formation_msgs_Mission> mission_filter_;
  nodes::Admission tick_admission_, output_admission_, obstacle_admission_, mission_admission_;
  tp::WriterDirectory directory_;
  tp::Topic<formation_msgs_WorldTick> tick_topic_;
  tp::Topic<formation_msgs_RobotOutput> output_topic_;       // for the writer
  tp::Topic<formation_msgs_RobotOutput> output_read_topic_;  // for the filtered reader
  tp::Topic<formation_msgs_ObstacleSet> obstacle_topic_;
  tp::Topic<formation_msgs_Mission> mission_topic_;
  tp::Reader<formation_msgs_WorldTick> tick_reader_;
  std::optional<tp::Reader<formation_msgs_RobotOutput>> output_reader_;  ///< direct only
  tp::Writer<formation_msgs_RobotOutput> output_writer_;
  tp::Topic<formation_msgs_RobotFailure> failure_topic_;
  tp::Writer<formation_msgs_RobotFailure>
      failure_writer_;  ///< a failed on-board step, for the world
  tp::Reader<formation_msgs_ObstacleSet> obstacle_reader_;
  tp::Reader<formation_msgs_Mission> mission_reader_;
  tp::ReadCondition tick_condition_;
  std::optional<tp::ReadCondition> output_condition_;  ///< direct only
  tp::ReadCondition setup_condition_;
  tp::ReadCondition obstacle_condition_;
  tp::GuardCondition shutdown_guard_;
  tp::GuardCondition wake_;  ///< set by a listener when the run has ended or failed
  tp::WaitSet waitset_;
  tp::Barrier presence_;           ///< "robot_<id>/present": this process exists
  tp::Barrier barrier_;            ///< "robot_<id>": matched with the world and every peer
  tp::ListenerLoop loop_;          ///< the run: its lock guards everything below
  bool tick_writer_seen_ = false;  ///< a live tick writer was matched at least once
  Clock::time_point
      no_writer_since_{};  ///< since when no tick writer is alive (zero: there is one)
  // The last two outputs written (step -1: none yet), for RepeatOutputs.
  std::array<formation_msgs_RobotOutput, 2> last_outputs_ = [] {
    std::array<formation_msgs_RobotOutput, 2> a{};
    a[0].step = a[1].step = -1;
    return a;
  }();
  bool world_gone_ = false;  ///< the world's tick instance went not alive
  std::vector<PeerState> team_;
  Clock::time_point progress_at_{}, last_repeat_{};
  Clock::time_point heard_at_{};  ///< when the last tick or output was taken
};

}  // namespace

int RunRobot(const Scenario& scenario, const RobotOptions& options,
             transport::ShutdownSignals& signals) {
  RobotNode node(scenario, options);
  const transport::ScopedWatch watch(signals, node.shutdown_guard());
  return node.Run(signals);
}

}  // namespace formation::robot
