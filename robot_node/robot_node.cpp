// robot_node: one robot of a multi-process run. It holds the robot's
// on-board navigation and tracking layers and learns everything else from
// DDS: its own pose and the team's membership from the world's tick, its
// peers' navigation states from their outputs, the obstacles from the world
// and the mission from the planner. Per tick it runs the same step function
// as the single-process simulator and publishes its output.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <climits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "formation/team.hpp"
#include "formation_io/scenario_file.hpp"
#include "formation_transport/convert.hpp"
#include "formation_transport/node_runtime.hpp"
#include "formation_transport/transport.hpp"

namespace {

using namespace formation;
namespace tp = formation::transport;
using Clock = std::chrono::steady_clock;

struct RobotOptions {
  std::string scenario_path;  ///< scenario YAML: this robot's own configuration
  int robot_id = -1;          ///< which robot of the scenario this process is
  bool realtime = false;      ///< use the latest peer data instead of waiting for the step's
  tp::NodeOptions node;
};

/// The last few outputs of one peer, by step (a peer is at most one step ahead).
struct PeerHistory {
  static constexpr int kDepth = 4;
  std::array<formation_msgs_RobotOutput, kDepth> outputs{};
  std::array<bool, kDepth> valid{};
  long long latest_step = -2;
  bool gone = false;  ///< its writer lost liveliness or was disposed (until its next sample)
  const formation_msgs_RobotOutput* Find(long long step) const {
    const int i = static_cast<int>(((step % kDepth) + kDepth) % kDepth);
    return valid[i] && outputs[i].step == step ? &outputs[i] : nullptr;
  }
  void Store(const formation_msgs_RobotOutput& out) {
    const int i = static_cast<int>(((out.step % kDepth) + kDepth) % kDepth);
    outputs[i] = out;
    valid[i] = true;
    latest_step = std::max(latest_step, static_cast<long long>(out.step));
    gone = false;
  }
  const formation_msgs_RobotOutput* Latest() const { return Find(latest_step); }
};

template <class Map>
std::vector<typename Map::key_type> Keys(const Map& map) {
  std::vector<typename Map::key_type> keys;
  for (const auto& entry : map) keys.push_back(entry.first);
  return keys;
}

using tp::Filtered;

const std::string kTick(tp::kWorldTickTopic), kOutput(tp::kRobotOutputTopic),
    kObstacles(tp::kObstaclesTopic), kMission(tp::kMissionTopic);

class RobotNode {
 public:
  RobotNode(const Scenario& scenario, const RobotOptions& options)
      : scenario_(scenario),
        options_(options),
        participant_(options.node.domain),
        tick_filter_(kTick, rejections_, tp::CheckWorldTick),
        output_filter_(kOutput, rejections_, tp::RobotOutputCheck(scenario)),
        obstacle_filter_(kObstacles, rejections_, tp::CheckObstacleSet),
        mission_filter_(kMission, rejections_, tp::CheckMission),
        tick_topic_(Filtered(tp::MakeTopic<formation_msgs_WorldTick>(
                                 participant_, tp::qos::WorldTick(options.node.lease())),
                             tick_filter_)),
        output_topic_(tp::MakeTopic<formation_msgs_RobotOutput>(
            participant_, tp::qos::RobotOutput(options.node.lease()))),
        output_read_topic_(Filtered(tp::MakeTopic<formation_msgs_RobotOutput>(
                                        participant_, tp::qos::RobotOutput(options.node.lease())),
                                    output_filter_)),
        obstacle_topic_(
            Filtered(tp::MakeTopic<formation_msgs_ObstacleSet>(participant_), obstacle_filter_)),
        mission_topic_(
            Filtered(tp::MakeTopic<formation_msgs_Mission>(participant_), mission_filter_)),
        tick_reader_(participant_, tick_topic_, tp::qos::WorldTickReader(options.node.lease()), 16),
        output_reader_(participant_, output_read_topic_,
                       tp::qos::RobotOutputReader(options.node.lease()), 64),
        output_writer_(participant_, output_topic_, tp::qos::RobotOutput(options.node.lease())),
        obstacle_reader_(participant_, obstacle_topic_, tp::qos::ObstacleSetReader(), 8),
        mission_reader_(participant_, mission_topic_, tp::qos::MissionReader(), 8),
        tick_condition_(tick_reader_),
        output_condition_(output_reader_),
        setup_condition_(mission_reader_),
        obstacle_condition_(obstacle_reader_),
        shutdown_guard_(participant_),
        wake_(participant_),
        waitset_(participant_),
        presence_(participant_, tp::Barrier::RobotNodeName(options.robot_id) + "/present",
                  "robot_present", options.robot_id),
        barrier_(participant_, tp::Barrier::RobotNodeName(options.robot_id), "robot",
                 options.robot_id) {
    waitset_.Attach(tick_condition_, 1);
    waitset_.Attach(output_condition_, 2);
    waitset_.Attach(setup_condition_, 3);
    waitset_.Attach(obstacle_condition_, 4);
    waitset_.Attach(shutdown_guard_, 5);
    barrier_.SetRejectionLog(&rejections_);
    barrier_.AllowRebind("planner");  // a restarted planner is a new participant
    for (const RobotSpec& r : scenario.robots) {
      if (r.id == options.robot_id) spec_ = r;
      if (r.id != options.robot_id) peers_[r.id] = PeerHistory{};
    }
    if (!spec_) {
      throw io::ScenarioError(options.scenario_path + ": no robot with id " +
                              std::to_string(options.robot_id) + " (--id)");
    }
  }

  tp::GuardCondition& shutdown_guard() { return shutdown_guard_; }

  struct Interrupted : std::runtime_error {
    Interrupted() : std::runtime_error("interrupted by a signal") {}
  };

  int Run(const tp::ShutdownSignals& signals) {
    signals_ = &signals;
    // Stage 0: on the domain (the world names the robots that are not, if the
    // start-up fails).
    presence_.Announce();
    // Stage 1: the mission and the environment (TRANSIENT_LOCAL).
    ReceiveSetup();
    // Stage 2: matched with the world and every peer, then ready.
    // The output reader ignores this participant's own writer
    // (qos::RobotOutputReader): the writer needs the world and every peer,
    // the reader every peer. Waits in short slices, to answer a signal.
    const auto n_peers = static_cast<uint32_t>(peers_.size());
    const Clock::time_point give_up = Clock::now() + options_.node.startup_timeout();
    const auto matched = [&](const auto& endpoint, uint32_t count) {
      while (!endpoint.WaitForMatched(count, std::chrono::milliseconds(100))) {
        if (signals.Requested()) throw Interrupted();
        if (Clock::now() > give_up) return false;
      }
      return true;
    };
    // The world's tick writer, from the participant that announced "world"
    // (a matched writer of anyone else does not count).
    while (!WorldTickMatched()) {
      if (signals.Requested()) throw Interrupted();
      if (Clock::now() > give_up) throw std::runtime_error("start-up: no world_node on the domain");
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (!matched(output_writer_, n_peers + 1) || !matched(output_reader_, n_peers)) {
      // Counted at once: peers that time out too leave and unmatch.
      const uint32_t peers_matched = output_reader_.MatchedCount();
      throw std::runtime_error("start-up: matched " + std::to_string(peers_matched) + " of " +
                               std::to_string(n_peers) + " peer robots within " +
                               std::to_string(options_.node.startup_timeout_s) + " s");
    }
    // The counts above would include an outsider's endpoints: check by the
    // participants that announced themselves as the world and as each peer.
    for (std::vector<std::string> missing; !(missing = UnmatchedPeers()).empty();) {
      if (signals.Requested()) throw Interrupted();
      if (Clock::now() > give_up) {
        throw std::runtime_error(
            "start-up: not matched with " + tp::Barrier::FormatMissing(missing).substr(9) +
            " (by participant) within " + std::to_string(options_.node.startup_timeout_s) + " s");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    barrier_.Announce();
    spdlog::info("ready: {} peers, {} obstacles, {} samples", n_peers,
                 model_.navigation.obstacles.size(), scenario_.StepCount());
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
    model_ = scenario_.Onboard();  // own configuration; mission and obstacles come from DDS
    CentreState centre;
    const Clock::time_point give_up = Clock::now() + options_.node.startup_timeout();
    dds_attach_t triggered[8];
    constexpr std::size_t kMaxCandidates = 16;  // bounded: one per writing participant
    while (!mission_msg || !have_obstacles) {
      if (signals_->Requested()) throw Interrupted();
      barrier_.Poll();
      mission_reader_.Take([&](const formation_msgs_Mission& m, const dds_sample_info_t& info) {
        if (!info.valid_data) return;
        if (const std::string why = tp::CheckMission(m); !why.empty()) {
          rejections_.Count(kMission, why);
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
              rejections_.Count(kObstacles, why);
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
          tp::ApplyMission(m, model_.navigation, centre);
          mission_msg = m;
        }
      }
      if (const auto world = barrier_.Owner("world"); world && !have_obstacles) {
        if (auto it = obstacle_sets.find(*world); it != obstacle_sets.end()) {
          model_.navigation.obstacles = it->second;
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
        throw std::runtime_error(
            std::string("start-up: no ") +
            (!mission_msg ? "mission from planner_node" : "obstacles from world_node") +
            " within " + std::to_string(options_.node.startup_timeout_s) + " s ('" + node +
            "' announced by " + (owner ? tp::FormatKey(*owner) : std::string("nobody")) +
            "; valid samples from: " + (writers.empty() ? "nobody" : writers) + ")");
      }
      waitset_.Wait(triggered, std::chrono::milliseconds(20));
    }
    for (const auto& [key, c] : missions) {
      if (key != *barrier_.Owner("planner")) rejections_.Count(kMission, tp::kImpostor);
    }
    for (const auto& [key, o] : obstacle_sets) {
      if (key != *barrier_.Owner("world")) rejections_.Count(kObstacles, tp::kImpostor);
    }
    waitset_.Detach(setup_condition_);
    waitset_.Detach(obstacle_condition_);
    // The planner may die later: the robot keeps this mission. Later
    // missions are taken (and outsiders' counted) but not applied.
    RobotState pose;
    pose.x_m = spec_->position_m.x();
    pose.y_m = spec_->position_m.y();
    pose.theta_rad = spec_->heading_rad;
    onboard_ = MakeOnboardState(pose, centre);
    agent_ = MakeAgentState(spec_->position_m);
    centre_ = centre;
  }

  enum class Source { kOwner, kOther, kUnbound, kGone };
  /// Who wrote a sample: the participant bound to `node`, another one, a
  /// writer while `node` has not announced itself yet, or a writer no longer
  /// matched (cannot be looked up).
  Source SourceOf(dds_entity_t reader, const dds_sample_info_t& info, const std::string& node) {
    const auto key = directory_.Lookup(reader, info.publication_handle);
    if (!key) return Source::kGone;
    auto owner = barrier_.Owner(node);
    if (!owner) {
      barrier_.Poll();
      owner = barrier_.Owner(node);
    }
    if (!owner) return Source::kUnbound;
    return *owner == *key ? Source::kOwner : Source::kOther;
  }

  /// Counts an outsider's sample by what is wrong with it (its step, or
  /// only its writer) and drops that writer's later samples at the filter.
  void RejectOutsider(const std::string& topic, tp::SampleFilterBase& filter,
                      const dds_sample_info_t& info, long long step, long long lowest,
                      long long highest) {
    rejections_.Count(topic, step < lowest    ? tp::kStepFromPast
                             : step > highest ? tp::kStepFromFuture
                                              : tp::kImpostor);
    filter.Deny(info.publication_handle);
  }

  void DrainOutputs() {
    output_reader_.Take([&](const formation_msgs_RobotOutput& out, const dds_sample_info_t& info) {
      heard_at_ = Clock::now();
      auto it = peers_.find(out.robot_id);
      if (it == peers_.end()) {
        if (out.robot_id != options_.robot_id) rejections_.Count(kOutput, tp::kUnknownRobot);
        return;
      }
      const Source from =
          SourceOf(output_reader_.Handle(), info, tp::Barrier::RobotNodeName(out.robot_id));
      if (!info.valid_data) {  // a peer left; the world's tick says so too, from the next tick
        if (from == Source::kOther) {
          rejections_.Count(kOutput, tp::kImpostor);  // an outsider's dispose
          output_filter_.Deny(info.publication_handle);
        } else if (!tp::IsAlive(info)) {
          it->second.gone = true;
        }
        return;
      }
      if (const std::string why = tp::CheckRobotOutput(out); !why.empty()) {
        rejections_.Count(kOutput, why);
        return;
      }
      if (from == Source::kOther) {
        // A peer at tick k publishes k-1 (repeats: k-2) .. k+1.
        RejectOutsider(kOutput, output_filter_, info, out.step, last_tick_ - 1, last_tick_ + 1);
        return;
      }
      it->second.Store(out);
    });
  }

  /// Takes later missions and obstacle sets: the robot keeps the ones it
  /// started with; an outsider's are counted and its writer dropped.
  void DrainSetup() {
    mission_reader_.Take([&](const formation_msgs_Mission&, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      // Not denied at the filter: a restarted planner writes from a new
      // participant that owns the name only once the old one has left.
      if (SourceOf(mission_reader_.Handle(), info, "planner") == Source::kOther) {
        rejections_.Count(kMission, tp::kImpostor);
      }
    });
    obstacle_reader_.Take([&](const formation_msgs_ObstacleSet&, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (SourceOf(obstacle_reader_.Handle(), info, "world") == Source::kOther) {
        rejections_.Count(kObstacles, tp::kImpostor);
        obstacle_filter_.Deny(info.publication_handle);
      }
    });
  }

  /// The world and the peers whose participant is not matched with this
  /// robot's output writer (world, peers) and reader (peers) yet. Peers are
  /// known by their "robot_<id>/present" announcement, made before setup.
  std::vector<std::string> UnmatchedPeers() {
    presence_.Poll();
    const auto readers = tp::WriterDirectory::MatchedSubscribers(output_writer_.Handle());
    const auto writers = tp::WriterDirectory::MatchedParticipants(output_reader_.Handle());
    std::vector<std::string> missing;
    const auto world = barrier_.Owner("world");
    if (!world || !readers.count(*world)) missing.push_back("world");
    for (const auto& [id, peer] : peers_) {
      const std::string name = tp::Barrier::RobotNodeName(id);
      const auto key = presence_.Owner(name + "/present");
      if (!key || !readers.count(*key) || !writers.count(*key)) missing.push_back(name);
    }
    return missing;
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
  // the tick and output readers calls Pump() on Cyclone's receive thread
  // (one thread wake-up per sample less than a waitset: docs/benchmarks.md).
  // This thread only watches: signals, a lost world, a silent peer, repeats.
  // Every member the run uses is guarded by mutex_.

  void Loop() {
    waitset_.Detach(tick_condition_);  // samples wake the listeners, not this thread
    waitset_.Detach(output_condition_);
    waitset_.Attach(wake_, 6);
    progress_at_ = last_repeat_ = Clock::now();
    const tp::DataListener on_tick(tick_reader_.Handle(), [this] { PumpFromListener(true); });
    const tp::DataListener on_output(output_reader_.Handle(), [this] { PumpFromListener(false); });
    dds_attach_t triggered[8];
    while (true) {
      {
        const std::lock_guard<std::mutex> lock(mutex_);
        if (error_) std::rethrow_exception(error_);
        if (done_) return;
        try {
          Pump();  // what arrived before the listeners, and the setup topics
          if (done_) return;
          Watchdog();
          if (signals_->Requested()) throw Interrupted();
        } catch (...) {
          // The run ends here: the listeners do nothing more (they may still
          // be called until the DataListeners are gone, while this unwinds).
          done_ = true;
          throw;
        }
      }
      waitset_.Wait(triggered, std::chrono::milliseconds(100));
      wake_.Take();
    }
  }

  /// A tick (once per step) takes everything, as Loop does; a peer's output
  /// (N - 1 per step) only the outputs: fewer takes per step at large N.
  void PumpFromListener(bool tick) {
    const tp::ReentryGuard reentry;
    if (!reentry.entered()) return;
    const std::lock_guard<std::mutex> lock(mutex_);
    if (done_ || error_) return;
    try {
      if (tick) {
        Pump();
      } else {
        DrainOutputs();
        TryStep();
      }
    } catch (...) {
      error_ = std::current_exception();  // rethrown by Loop on this node's thread
    }
    if (done_ || error_) wake_.Set(true);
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
        if (from == Source::kOther) {
          rejections_.Count(kTick, tp::kImpostor);  // an outsider's dispose
          tick_filter_.Deny(info.publication_handle);
        } else if (!tp::IsAlive(info)) {
          world_gone_ = true;
        }
        return;
      }
      if (const std::string why = tp::CheckWorldTick(t); !why.empty()) {
        rejections_.Count(kTick, why);
        return;
      }
      if (from != Source::kOwner) {
        // Bound before the barrier: only an outsider (or a writer gone).
        if (from == Source::kOther) {
          RejectOutsider(kTick, tick_filter_, info, t.step, last_tick_ + 1,
                         options_.realtime ? LLONG_MAX : last_tick_ + 1);
        }
        return;
      }
      if (t.step <= last_tick_) return;  // a repeat (the world repeats a tick it waits on)
      if (has_pending_ && t.step < pending_step_) return;
      pending_step_ = t.step;
      pending_poses_.assign(t.robots._buffer, t.robots._buffer + t.robots._length);
      has_pending_ = true;
    });
  }

  /// Accepts a pending tick and, once every active peer's output of the
  /// previous step is in (lockstep), runs the on-board step and publishes.
  void TryStep() {
    if (has_pending_) {
      const long long k = pending_step_;
      // Stage 1: membership and own pose from the tick. The world does not
      // wait for a robot it has made inactive, so that robot may miss the
      // tick that says so (keep-last) and see a later one: leave first.
      const formation_msgs_RobotPose* self = nullptr;
      for (const auto& p : pending_poses_) {
        if (p.robot_id == options_.robot_id) self = &p;
      }
      if (!self)
        throw std::runtime_error("tick " + std::to_string(k) + " does not list this robot");
      if (!self->active) {
        spdlog::info("inactive in tick {}: leaving the formation", k);
        formation_msgs_RobotOutput key{};
        key.robot_id = options_.robot_id;
        output_writer_.Dispose(key);
        done_ = true;
        return;
      }
      if (last_tick_ >= 0 && k != last_tick_ + 1 && !options_.realtime) {
        throw std::runtime_error("lockstep broken: tick " + std::to_string(k) + " after " +
                                 std::to_string(last_tick_));
      }
      last_tick_ = k;
      poses_.swap(pending_poses_);
      has_pending_ = false;
      accepted_ = true;
      accepted_at_ = Clock::now();
      scan_from_ = 0;
    }
    if (!accepted_) return;
    const long long k = last_tick_;
    // Stage 2: the exchange of sample k: every active robot's navigation
    // state after step k-1 (initial states at k = 0), ascending id. Called
    // once per arriving output: the scan for missing peers resumes where
    // the last call stopped (outputs, once in, stay).
    if (k > 0 && !options_.realtime) {
      for (; scan_from_ < poses_.size(); ++scan_from_) {
        const formation_msgs_RobotPose& p = poses_[scan_from_];
        if (!p.active || p.robot_id == options_.robot_id) continue;
        const PeerHistory& peer = peers_[p.robot_id];
        if (!peer.Find(k - 1) && !peer.gone) return;  // more to come (Watchdog times out)
      }
    }
    team_.clear();
    for (const auto& p : poses_) {
      if (!p.active) continue;
      if (p.robot_id == options_.robot_id) {
        team_.push_back({p.robot_id, agent_.p_m, agent_.v_mps});
        continue;
      }
      if (k == 0) {
        team_.push_back({p.robot_id, Vec2(p.x_m, p.y_m), Vec2::Zero()});
        continue;
      }
      // A peer that died after the world took its output k-1 may not have
      // sent it here: its latest state then (the run is no longer the
      // simulator's anyway).
      const PeerHistory& peer = peers_[p.robot_id];
      const formation_msgs_RobotOutput* out = peer.Find(k - 1);  // in, or gone (scan above)
      if (!out) {
        out = peer.Latest();
        ++stale_peers_;
      }
      team_.push_back(out ? tp::PeerFromOutput(*out)
                          : PeerState{p.robot_id, Vec2(p.x_m, p.y_m), Vec2::Zero()});
    }
    std::sort(team_.begin(), team_.end(),
              [](const PeerState& a, const PeerState& b) { return a.robot_id < b.robot_id; });
    // Stage 3: the on-board step, exactly as the simulator runs it.
    const formation_msgs_RobotPose* self = nullptr;
    for (const auto& p : poses_) {
      if (p.robot_id == options_.robot_id) self = &p;
    }
    const double dt = scenario_.navigation.sample_time_s;
    RobotState pose{self->x_m, self->y_m, self->theta_rad, self->v_mps, self->omega_radps};
    formation_msgs_RobotOutput out{};
    if (scenario_.kind == ScenarioKind::kNavigation) {
      StepNavigation(model_.navigation, options_.robot_id, team_, agent_, centre_);
      out = tp::MakeRobotOutput(options_.robot_id, k, k * dt, agent_, centre_, model_.navigation,
                                nullptr);
    } else {
      const OnboardOutput o =
          scenario_.kind == ScenarioKind::kTracking
              ? StepTrackingOnly(scenario_, options_.robot_id, onboard_, pose, k * dt)
              : StepOnboard(model_, options_.robot_id, onboard_, {k, pose, team_});
      agent_ = onboard_.agent;
      centre_ = onboard_.centre;
      out =
          tp::MakeRobotOutput(options_.robot_id, k, k * dt, agent_, centre_, model_.navigation, &o);
    }
    // Stage 4: publish (not delivered to this participant's own reader).
    output_writer_.Write(out);
    last_outputs_[0] = last_outputs_[1];
    last_outputs_[1] = out;
    accepted_ = false;
    progress_at_ = Clock::now();
    if (k + 1 >= scenario_.StepCount()) {
      spdlog::info("answered the last sample ({}); {} rejected samples, {} stale peer states", k,
                   rejections_.Total(), stale_peers_);
      done_ = true;
    }
  }

  /// The node thread's checks, every 100 ms or when woken: a lost world, a
  /// silent peer, and the repeat of the last outputs when nothing moves.
  void Watchdog() {
    const Clock::time_point now = Clock::now();
    const auto give_up = 20 * options_.node.lease();
    if (world_gone_) throw WorldLost();
    // No live tick writer: the world is gone only once a writer was seen
    // (right after start-up the count can still be 0) and the count has
    // stayed 0 for a lease (a robot resumed after SIGSTOP sees its
    // liveliness timers fire before the queued ticks are read).
    if (tick_reader_.AliveWriterCount() > 0) {
      tick_writer_seen_ = true;
      no_writer_since_ = Clock::time_point{};
    } else if (tick_writer_seen_) {
      if (no_writer_since_ == Clock::time_point{}) no_writer_since_ = now;
      if (now - no_writer_since_ >= options_.node.lease()) throw WorldLost();
    }
    if (accepted_ && now - accepted_at_ > give_up) {
      std::string silent;
      for (const auto& p : poses_) {
        if (!p.active || p.robot_id == options_.robot_id) continue;
        if (!peers_[p.robot_id].Find(last_tick_ - 1)) silent = std::to_string(p.robot_id);
      }
      throw std::runtime_error("sample " + std::to_string(last_tick_) + ": no output of robot " +
                               silent + " for step " + std::to_string(last_tick_ - 1));
    }
    if (!accepted_ && now - progress_at_ > give_up) throw WorldLost();
    // Nothing arrived and nothing moved for 100 ms: a peer or the world
    // whose copy was pushed out of its history by an outsider's burst gets
    // it again. (Not merely "no step for 100 ms": with many robots a step
    // can take longer, and repeats would then only add load.)
    if (now - std::max({progress_at_, heard_at_, last_repeat_}) >= std::chrono::milliseconds(100)) {
      RepeatOutputs();
      last_repeat_ = now;
    }
  }

  struct WorldLost : std::runtime_error {
    WorldLost()
        : std::runtime_error(
              "world_node lost (no live tick writer within the lease): stopping the wheels") {}
  };

  const Scenario& scenario_;
  const RobotOptions& options_;
  const tp::ShutdownSignals* signals_ = nullptr;
  tp::Participant participant_;
  tp::RejectionLog rejections_;  // before the filters and the barrier that count into it
  tp::SampleFilter<formation_msgs_WorldTick>
      tick_filter_;  // before the topics they are installed on
  tp::SampleFilter<formation_msgs_RobotOutput> output_filter_;
  tp::SampleFilter<formation_msgs_ObstacleSet> obstacle_filter_;
  tp::SampleFilter<formation_msgs_Mission> mission_filter_;
  tp::WriterDirectory directory_;
  tp::Topic<formation_msgs_WorldTick> tick_topic_;
  tp::Topic<formation_msgs_RobotOutput> output_topic_;       // for the writer
  tp::Topic<formation_msgs_RobotOutput> output_read_topic_;  // for the filtered reader
  tp::Topic<formation_msgs_ObstacleSet> obstacle_topic_;
  tp::Topic<formation_msgs_Mission> mission_topic_;
  tp::Reader<formation_msgs_WorldTick> tick_reader_;
  tp::Reader<formation_msgs_RobotOutput> output_reader_;
  tp::Writer<formation_msgs_RobotOutput> output_writer_;
  tp::Reader<formation_msgs_ObstacleSet> obstacle_reader_;
  tp::Reader<formation_msgs_Mission> mission_reader_;
  tp::ReadCondition tick_condition_;
  tp::ReadCondition output_condition_;
  tp::ReadCondition setup_condition_;
  tp::ReadCondition obstacle_condition_;
  tp::GuardCondition shutdown_guard_;
  tp::GuardCondition wake_;  ///< set by a listener when the run has ended or failed
  tp::WaitSet waitset_;
  tp::Barrier presence_;  ///< "robot_<id>/present": this process exists
  tp::Barrier barrier_;   ///< "robot_<id>": matched with the world and every peer
  std::optional<RobotSpec> spec_;
  std::map<int, PeerHistory> peers_;
  OnboardModel model_;
  OnboardState onboard_;
  AgentState agent_;
  CentreState centre_;
  long long last_tick_ = -1;
  bool tick_writer_seen_ = false;  ///< a live tick writer was matched at least once
  Clock::time_point
      no_writer_since_{};  ///< since when no tick writer is alive (zero: there is one)
  // The last two outputs written (step -1: none yet), for RepeatOutputs.
  std::array<formation_msgs_RobotOutput, 2> last_outputs_ = [] {
    std::array<formation_msgs_RobotOutput, 2> a{};
    a[0].step = a[1].step = -1;
    return a;
  }();
  long long stale_peers_ = 0;
  // The run (Loop): guarded by mutex_, shared by the listeners and Loop.
  std::mutex mutex_;
  std::exception_ptr error_;     ///< what a listener's Pump threw
  bool done_ = false;            ///< answered the last sample, or left the formation
  bool world_gone_ = false;      ///< the world's tick instance went not alive
  long long pending_step_ = -1;  ///< newest tick beyond last_tick_ (its poses: pending_poses_)
  std::vector<formation_msgs_RobotPose> pending_poses_;
  bool has_pending_ = false;
  bool accepted_ = false;  ///< tick last_tick_ accepted, its exchange not complete yet
  std::vector<formation_msgs_RobotPose> poses_;  ///< of the accepted tick
  std::vector<PeerState> team_;
  Clock::time_point accepted_at_{}, progress_at_{}, last_repeat_{};
  Clock::time_point heard_at_{};  ///< when the last tick or output was taken
  std::size_t scan_from_ = 0;     ///< poses_ before it have their exchange in
};

}  // namespace

int main(int argc, char** argv) {
  tp::ShutdownSignals signals;
  RobotOptions options;
  CLI::App app{
      "robot_node: one robot of a multi-process formation run (navigation and tracking\n"
      "layers on board). Learns its pose, its peers, the obstacles and the mission from DDS."};
  app.add_option("scenario", options.scenario_path,
                 "scenario YAML file (this robot's configuration)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--id", options.robot_id, "robot id in the scenario")->required();
  app.add_flag("--realtime", options.realtime, "real-time clock mode: use the latest peer states");
  tp::AddNodeOptions(app, options.node);
  CLI11_PARSE(app, argc, argv);
  tp::SetUpLogging("robot_" + std::to_string(options.robot_id), options.node.log_level);
  try {
    const Scenario scenario = io::LoadScenario(options.scenario_path);
    tp::ConfigureTransport(options.node, static_cast<int>(scenario.robots.size()));
    RobotNode node(scenario, options);
    const tp::ScopedWatch watch(signals, node.shutdown_guard());
    return node.Run(signals);
  } catch (const io::ScenarioError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const RobotNode::Interrupted& e) {
    spdlog::warn("{}: stopping", e.what());
    return 130;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
