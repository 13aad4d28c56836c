// formation_spy replay: republishes a recording with its original timing.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <optional>
#include <set>
#include <thread>

#include "commands.hpp"
#include "formation_dds/error.hpp"
#include "formation_transport/topics.hpp"
#include "project_topics.hpp"
#include "recording.hpp"

namespace formation::spy {
namespace tp = formation::transport;
namespace runtime = formation::runtime;
namespace dds = formation::dds;
using Clock = std::chrono::steady_clock;

void AddReplayOptions(CLI::App& app, ReplayOptions& o) {
  app.add_option("recording", o.recording,
                 "recording directory (formation_spy record) or MCAP file (record --format mcap, "
                 "convert), told apart by the MCAP magic bytes")
      ->required()
      ->check(CLI::ExistingPath);
  AddDdsOptions(app, o.dds);
  app.add_option("--rate", o.rate,
                 "time scale: 1 the original inter-sample timing, 2 twice as fast, 0 as fast as "
                 "possible (default 1)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--clock", o.clock,
                 "whose times order and pace the samples: source (default: the writers' source "
                 "timestamps, the order in which the run wrote them, exact on one host) or "
                 "reception (the recorder's t_s: the order it took them in, batch by batch); a "
                 "recording without source timestamps (MCAP) is replayed on reception times")
      ->check(CLI::IsMember({"source", "reception"}));
  app.add_option(
         "--lease", o.lease_s,
         "liveliness lease the replayed world_tick/robot_output writers offer [s]; must be <= "
         "the lease of the readers (a node started with --lease L needs <= L; default 1)")
      ->check(CLI::Range(0.05, 3600.0));
  app.add_option("--topics", o.topics, "only these topics (default: every topic in the recording)")
      ->delimiter(',');
  app.add_option("--skip-robot", o.skip_robots,
                 "leave out this robot's robot_output and ready samples, and stand in for the "
                 "robot_output readers of the world and the replayed robots: a robot_node started "
                 "with that id then runs against the recording (repeatable)")
      ->delimiter(',');
  app.add_flag("--lockstep", o.lockstep,
               "with --skip-robot: play the world's part for the skipped robots: before each tick "
               "k+1, wait for their outputs of step k (up to 20 leases), and compare every output "
               "with the recorded one (exit 1 if one differs, 3 if a robot does not answer); the "
               "first tick waits for their ready announcements (--timeout)");
  app.add_option("--min-readers", o.min_readers,
                 "before publishing, wait until one of the replay's writers has this many readers "
                 "of other processes matched (default 0: start at once)")
      ->check(CLI::NonNegativeNumber);
  app.add_option(
         "--timeout", o.timeout_s,
         "how long to wait for --min-readers, and with --lockstep for the skipped robots to "
         "announce themselves ready [s] (default 10; exit 3)")
      ->check(CLI::Range(0.05, 1e6));
  app.add_option("--linger", o.linger_s,
                 "keep the writers this long after the last sample [s], so late joiners of the "
                 "transient-local topics still get them (default 1)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("-q,--quiet", o.quiet, "no summary on stderr");
}

namespace {

struct Event {
  long long t_ns;     // ordering and pacing time (source timestamp or reception time)
  std::size_t topic;  // index into publishers
  const RecordedSample* sample;
};

// --lockstep: takes the skipped robots' outputs from a stand-in reader and
// compares them with the recorded ones.
class Referee {
 public:
  Referee(Tap& reader, const std::vector<int>& robots) : reader_(reader) {
    for (int id : robots) answered_[id] = -1;
  }
  void Expect(int robot, long long step, const Json* sample) { recorded_[{robot, step}] = sample; }

  void Poll() {
    reader_.Take([&](const Json& s, bool valid, const dds_sample_info_t&) {
      if (!valid) return;
      const int id = s.value("robot_id", -1);
      auto it = answered_.find(id);
      if (it == answered_.end()) return;
      const long long step = s.value("step", -1LL);
      it->second = std::max(it->second, step);
      ++outputs_;
      auto rec = recorded_.find({id, step});
      if (rec == recorded_.end()) {
        ++unexpected_;
      } else if (s == *rec->second) {
        ++identical_;
      } else if (++different_ == 1) {
        std::string fields;
        for (auto f = s.begin(); f != s.end(); ++f) {
          if (!rec->second->contains(f.key()) || (*rec->second)[f.key()] != f.value()) {
            fields += (fields.empty() ? "" : ", ") + f.key() + " " + f.value().dump() +
                      " (recorded " + rec->second->value(f.key(), Json()).dump() + ")";
          }
        }
        first_difference_ =
            "robot " + std::to_string(id) + " step " + std::to_string(step) + ": " + fields;
      }
    });
  }
  /// Robots active in tick `step` (its JSON) that have not answered it yet
  /// ("" if all have).
  std::string Missing(long long step, const Json& tick) const {
    std::string m;
    for (const auto& [id, last] : answered_) {
      bool active = false;
      for (const Json& r : tick.value("robots", Json::array()))
        active = active || (r.value("robot_id", -1) == id && r.value("active", false));
      if (active && last < step) m += (m.empty() ? "robot " : ", robot ") + std::to_string(id);
    }
    return m;
  }
  std::string Summary() const {
    return std::to_string(outputs_) + " outputs of the skipped robots, " +
           std::to_string(identical_) + " identical to the recording, " +
           std::to_string(different_) + " different" +
           (unexpected_ ? ", " + std::to_string(unexpected_) + " of steps not in the recording"
                        : "");
  }
  long long different() const { return different_; }
  const std::string& first_difference() const { return first_difference_; }
  dds_entity_t reader() const { return reader_.reader(); }

 private:
  Tap& reader_;
  std::map<int, long long> answered_;
  std::map<std::pair<int, long long>, const Json*> recorded_;
  long long outputs_ = 0, identical_ = 0, different_ = 0, unexpected_ = 0;
  std::string first_difference_;
};

bool Skipped(const ReplayOptions& o, const TopicSpec& spec, const RecordedSample& s) {
  if (o.skip_robots.empty()) return false;
  int id = -1;
  if (spec.name == tp::kRobotOutputTopic || spec.name == tp::kReadyTopic) {
    if (s.data.contains("robot_id")) id = s.data["robot_id"].get<int>();
    if (s.data.contains("node")) {
      const std::string node = s.data["node"].get<std::string>();
      if (node.rfind("robot_", 0) == 0) id = std::atoi(node.c_str() + 6);
    }
  } else {
    return false;
  }
  return std::find(o.skip_robots.begin(), o.skip_robots.end(), id) != o.skip_robots.end();
}

/// Index of the sample lists of `specs` in a recording.
std::vector<const std::vector<RecordedSample>*> SamplesOf(
    RecordingReader& recording, const std::vector<const TopicSpec*>& specs) {
  std::vector<const std::vector<RecordedSample>*> samples;
  for (const TopicSpec* spec : specs)
    samples.push_back(&recording.Samples(std::string(spec->name)));
  return samples;
}

/// A replay in its stages, which Run takes in order: the topics, the clock,
/// the writers and the events, the two reorderings of reception times, the
/// stand-in readers, the wait for readers, the publishing, the summary.
class Replay {
 public:
  Replay(const ReplayOptions& o, runtime::ShutdownSignals& signals)
      : o_(o), signals_(signals), path_(o.recording), recording_(path_) {}

  int Run() {
    ChooseTopics();
    ChooseClock();
    session_.emplace(o_.dds, signals_);
    if (o_.lockstep && o_.skip_robots.empty())
      throw SpyError(kUsage, "--lockstep needs --skip-robot");
    PlanWriters();
    std::stable_sort(events_.begin(), events_.end(), ByTime);
    bool moved = PlaceOutputsBetweenTicks();
    moved = MoveSetUpBeforeTickZero() || moved;
    if (moved) std::stable_sort(events_.begin(), events_.end(), ByTime);
    if (events_.empty())
      throw SpyError(kFailure,
                     path_.string() + ": nothing to replay (no samples of the selected topics)");
    MakeStandInReaders();
    if (!AwaitReaders()) return kInterrupted;
    Publish();
    return Finish();
  }

 private:
  static bool ByTime(const Event& a, const Event& b) { return a.t_ns < b.t_ns; }
  Session& session() { return *session_; }

  /// The topics to replay: --topic, or every project topic the recording holds.
  /// A directory or an MCAP file; an MCAP file is read and checked whole (by
  /// the constructor), before anything is published.
  void ChooseTopics() {
    if (o_.topics.empty()) {
      if (recording_.is_mcap()) {
        for (const TopicSpec& t : ProjectTopics()) {
          if (!recording_.Samples(std::string(t.name)).empty()) specs_.push_back(&t);
        }
      } else {
        for (const Json& t : recording_.index().value("topics", Json::array())) {
          const TopicSpec* spec = FindProjectTopic(t.value("name", ""));
          if (spec != nullptr) specs_.push_back(spec);
        }
      }
    } else {
      specs_ = SelectTopics(o_.topics);
    }
    samples_ = SamplesOf(recording_, specs_);
  }

  /// One clock for the whole replay: the source timestamps only if every
  /// sample has one (an MCAP file keeps none of the samples', only of the
  /// state changes; mixing the two clocks would misorder and stall the replay).
  void ChooseClock() {
    by_source_ = o_.clock == "source";
    for (const auto* list : samples_) {
      for (const RecordedSample& s : *list) by_source_ = by_source_ && s.source_timestamp_ns > 0;
    }
    if (o_.clock == "source" && !by_source_ && !o_.quiet) {
      std::fprintf(stderr,
                   "formation_spy replay: %s has no source timestamps%s: ordered and paced by "
                   "reception time (--clock reception)\n",
                   path_.string().c_str(), recording_.is_mcap() ? " (MCAP)" : "");
    }
  }

  /// One writer per topic, except robot_output: one per recorded robot, as in
  /// the run (a robot_node counts its peers' writers at start-up); an event
  /// per sample that is not a skipped robot's.
  void PlanWriters() {
    std::map<std::pair<std::size_t, int>, std::size_t> robot_writer;  // (topic, robot) -> publisher
    const auto lease = Seconds(o_.lease_s);
    for (std::size_t i = 0; i < specs_.size(); ++i) {
      const bool per_robot = specs_[i]->name == tp::kRobotOutputTopic;
      std::size_t shared = 0;
      if (!per_robot) {
        shared = publishers_.size();
        publishers_.push_back(MakePublisher(session().participant(), *specs_[i], lease));
      }
      for (const RecordedSample& s : *samples_[i]) {
        if (Skipped(o_, *specs_[i], s)) {
          if (per_robot && s.valid) skipped_outputs_.push_back(&s);
          continue;
        }
        std::size_t target = shared;
        if (per_robot) {
          const int id = s.data.value("robot_id", -1);
          auto [it, added] = robot_writer.try_emplace({i, id}, publishers_.size());
          if (added)
            publishers_.push_back(MakePublisher(session().participant(), *specs_[i], lease));
          target = it->second;
          replayed_robots_.insert(id);
        }
        events_.push_back(
            {by_source_ ? s.source_timestamp_ns : std::llround(s.t_s * 1e9), target, &s});
      }
    }
  }

  std::string_view TopicOf(const Event& e) const { return publishers_[e.topic]->spec().name; }

  /// Reception times only: in a lockstep run the robots' outputs of step k
  /// came after the world's tick k and before its tick k+1 (it waits for
  /// them), but the recorder takes a batch topic by topic (several ticks, then
  /// several outputs of each robot), and a robot_node reader keeps only the
  /// last two outputs of a peer; so an output of step k is moved to just after
  /// the first tick k, or just before the first tick k+1. Source timestamps
  /// are replayed as they are (they have this order in a lockstep run, and a
  /// real-time run's late outputs stay late). True if an event moved.
  bool PlaceOutputsBetweenTicks() {
    for (const Event& e : events_) {
      if (by_source_) break;
      if (e.sample->valid && TopicOf(e) == tp::kWorldTickTopic)
        first_tick_ns_.try_emplace(e.sample->data.value("step", -1LL), e.t_ns);
    }
    bool moved = false;
    for (Event& e : events_) {
      if (!e.sample->valid || TopicOf(e) != tp::kRobotOutputTopic) continue;
      const long long step = e.sample->data.value("step", -1LL);
      const auto tick = first_tick_ns_.find(step), next = first_tick_ns_.find(step + 1);
      long long t = e.t_ns;
      if (tick != first_tick_ns_.end()) t = std::max(t, tick->second + 1);
      if (next != first_tick_ns_.end()) t = std::min(t, next->second - 1);
      if (t != e.t_ns) {
        e.t_ns = t;
        moved = true;
      }
    }
    return moved;
  }

  /// Reception times only: the set-up samples (the mission, the obstacles,
  /// each node's announcement) were all written before tick 0 in the run (the
  /// world publishes it once every robot has them), but a recorder that
  /// joined late gets them as historical data, possibly after its first ticks
  /// and outputs. The first sample of each is moved to just before the first
  /// tick 0; --lockstep would otherwise wait at tick 0 for a robot that cannot
  /// be ready without them. Later ones (a restarted planner's announcement, a
  /// new mission) keep their place. True if an event moved.
  bool MoveSetUpBeforeTickZero() {
    if (by_source_ || !first_tick_ns_.count(0)) return false;
    const long long tick0 = first_tick_ns_.at(0);
    std::set<std::string> seen;  // topic, and the node for announcements
    bool moved = false;
    for (Event& e : events_) {
      const std::string_view topic = TopicOf(e);
      if (!e.sample->valid || (topic != tp::kMissionTopic && topic != tp::kObstaclesTopic &&
                               topic != tp::kReadyTopic)) {
        continue;
      }
      std::string key(topic);
      if (topic == tp::kReadyTopic) key += "/" + e.sample->data.value("node", std::string());
      if (seen.insert(key).second && e.t_ns >= tick0) {
        e.t_ns = tick0 - 1;
        moved = true;
      }
    }
    return moved;
  }

  /// Stand-ins for the readers of robot_output of the world and of every
  /// replayed robot, so that a robot_node started for a skipped robot finds
  /// the readers it waits for at start-up (world + peers + itself); with
  /// --lockstep the first is the referee's, and a reader of the skipped
  /// robots' ready announcements.
  void MakeStandInReaders() {
    if (!o_.skip_robots.empty()) {
      for (std::size_t n = 0; n < replayed_robots_.size() + 1; ++n) {
        // The first is reliable: with --lockstep it is the referee's reader.
        stand_ins_.push_back(
            MakeTap(session().participant(), *FindProjectTopic(tp::kRobotOutputTopic), n > 0));
      }
    }
    if (!o_.lockstep) return;
    referee_ = std::make_unique<Referee>(*stand_ins_.front(), o_.skip_robots);
    for (const RecordedSample* s : skipped_outputs_) {
      referee_->Expect(s->data.value("robot_id", -1), s->data.value("step", -1LL), &s->data);
    }
    referee_condition_ = std::make_unique<dds::ReadCondition>(referee_->reader(), DDS_ANY_STATE);
    session().waitset().Attach(*referee_condition_, 1);
    ready_reader_ = MakeTap(session().participant(), *FindProjectTopic(tp::kReadyTopic), false);
  }

  /// --lockstep: before the first tick, the skipped robots' ready
  /// announcements (they announce once matched with everything), as the world.
  void AwaitReady() {
    std::set<std::string> missing;
    for (int id : o_.skip_robots) missing.insert("robot_" + std::to_string(id));
    const Clock::time_point give_up = Clock::now() + Seconds(o_.timeout_s);
    for (;;) {
      ready_reader_->Take([&](const Json& r, bool valid, const dds_sample_info_t&) {
        if (valid && r.value("role", "") == "robot") missing.erase(r.value("node", ""));
      });
      if (missing.empty() || session().Stopped()) return;
      if (Clock::now() > give_up) {
        std::string names;
        for (const std::string& n : missing) names += (names.empty() ? "" : ", ") + n;
        throw SpyError(kNotFound, "--lockstep: " + names + " not ready on domain " +
                                      std::to_string(session().domain()) + " within " +
                                      std::to_string(o_.timeout_s) +
                                      " s (start robot_node --id ... first)");
      }
      session().Wait(std::chrono::milliseconds(20));
    }
  }

  /// --lockstep: waits until every skipped robot has answered `step`.
  void AwaitAnswers(long long step) {
    const Clock::time_point give_up = Clock::now() + Seconds(20 * o_.lease_s);
    for (;;) {
      referee_->Poll();
      const std::string missing = referee_->Missing(step, *tick_json_);
      if (missing.empty() || session().Stopped()) return;
      if (Clock::now() > give_up) {
        throw SpyError(kNotFound, "--lockstep: no output of step " + std::to_string(step) +
                                      " from " + missing + " within " +
                                      std::to_string(20 * o_.lease_s) + " s (" +
                                      referee_->Summary() + ")");
      }
      session().Wait(std::chrono::milliseconds(100));
    }
  }

  uint32_t MatchedReaders() const {
    uint32_t n = 0;
    for (const auto& p : publishers_) n = std::max(n, p->MatchedRemoteReaders());
    return n;
  }

  /// --min-readers: waits until that many remote readers match a writer.
  /// False if interrupted.
  bool AwaitReaders() {
    if (o_.min_readers <= 0) return true;
    const Clock::time_point until = Clock::now() + Seconds(o_.timeout_s);
    while (MatchedReaders() < static_cast<uint32_t>(o_.min_readers)) {
      if (session().Stopped()) return false;
      if (Clock::now() >= until) {
        throw SpyError(kNotFound, "only " + std::to_string(MatchedReaders()) + " of " +
                                      std::to_string(o_.min_readers) +
                                      " readers matched on domain " +
                                      std::to_string(session().domain()) + " within " +
                                      std::to_string(o_.timeout_s) + " s");
      }
      session().Wait(std::chrono::milliseconds(10));
    }
    return true;
  }

  /// Writes (or disposes) every event at its time over --rate; with
  /// --lockstep, as the world, the skipped robots' outputs of step k before
  /// tick k+1.
  void Publish() {
    start_ = Clock::now();
    const long long t0 = events_.front().t_ns;
    for (const Event& e : events_) {
      if (o_.rate > 0) {
        const Clock::time_point due =
            start_ + Seconds(static_cast<double>(e.t_ns - t0) * 1e-9 / o_.rate);
        while (Clock::now() < due) {
          if (session().Stopped()) break;
          std::this_thread::sleep_for(
              std::min<Clock::duration>(due - Clock::now(), std::chrono::milliseconds(50)));
        }
      }
      if (session().Stopped()) break;
      for (std::size_t n = referee_ ? 1 : 0; n < stand_ins_.size(); ++n) {
        stand_ins_[n]->Take([](const Json&, bool, const dds_sample_info_t&) {});
      }
      Publisher& p = *publishers_[e.topic];
      if (referee_ && e.sample->valid && p.spec().name == tp::kWorldTickTopic) {
        if (last_tick_ < 0) AwaitReady();
        if (last_tick_ >= 0) AwaitAnswers(last_tick_);  // as the world: outputs k before tick k+1
        last_tick_ = e.sample->data.value("step", -1LL);
        tick_json_ = &e.sample->data;
      }
      try {
        if (e.sample->valid) {
          p.Write(e.sample->data);
          ++written_;
        } else if (p.spec().keyed) {
          p.Dispose(e.sample->data);
          ++disposed_;
        }
      } catch (const dds::DdsError&) {
        throw;
      } catch (const SpyError&) {
        throw;
      } catch (const std::runtime_error& ex) {  // a sample that does not decode
        ++rejected_;
        std::fprintf(stderr, "formation_spy replay: %s sample at t = %.6f s not replayed: %s\n",
                     std::string(p.spec().name).c_str(), e.sample->t_s, ex.what());
      }
    }
    if (referee_ && last_tick_ >= 0 && !session().Stopped()) AwaitAnswers(last_tick_);
  }

  /// Acknowledgements, --linger, the summary line and the exit code; with
  /// --lockstep, the referee's verdict.
  int Finish() {
    const bool interrupted = session().Stopped();
    for (const auto& p : publishers_) p->WaitForAcks(std::chrono::seconds(5));
    const Clock::time_point linger_until = Clock::now() + Seconds(o_.linger_s);
    while (!session().Stopped() && Clock::now() < linger_until)
      session().Wait(std::chrono::milliseconds(50));
    if (!o_.quiet) {
      std::fprintf(stderr,
                   "formation_spy replay: %lld samples written, %lld disposes, %lld rejected, in "
                   "%.3f s on domain %d%s\n",
                   written_, disposed_, rejected_,
                   std::chrono::duration<double>(Clock::now() - start_).count(), session().domain(),
                   interrupted ? " (interrupted)" : "");
    }
    if (interrupted) return kInterrupted;
    if (referee_) {
      referee_->Poll();
      std::fprintf(stderr, "formation_spy replay --lockstep: %s\n", referee_->Summary().c_str());
      if (referee_->different() > 0) {
        throw SpyError(kFailure,
                       "outputs differ from the recording; first: " + referee_->first_difference());
      }
    }
    return rejected_ > 0 ? kFailure : kOk;
  }

  const ReplayOptions& o_;
  runtime::ShutdownSignals& signals_;
  const std::filesystem::path path_;
  RecordingReader recording_;
  std::vector<const TopicSpec*> specs_;
  std::vector<const std::vector<RecordedSample>*> samples_;  ///< one list per spec
  bool by_source_ = false;  ///< ordered and paced by source timestamps (else reception)
  // The DDS entities below are destroyed before the session that owns their participant.
  std::optional<Session> session_;
  std::vector<std::unique_ptr<Publisher>> publishers_;
  std::vector<Event> events_;
  std::set<int> replayed_robots_;
  std::vector<const RecordedSample*> skipped_outputs_;
  std::map<long long, long long> first_tick_ns_;  ///< step -> time of its first tick
  std::vector<std::unique_ptr<Tap>> stand_ins_;
  std::unique_ptr<Referee> referee_;
  std::unique_ptr<dds::ReadCondition> referee_condition_;
  std::unique_ptr<Tap> ready_reader_;
  Clock::time_point start_;
  long long written_ = 0, disposed_ = 0, rejected_ = 0;
  long long last_tick_ = -1;         ///< step of the last tick written (-1: none yet)
  const Json* tick_json_ = nullptr;  ///< the last tick written
};

}  // namespace

int RunReplay(const ReplayOptions& o, runtime::ShutdownSignals& signals) {
  return Replay(o, signals).Run();
}

}  // namespace formation::spy
