// formation_spy replay: republishes a recording with its original timing.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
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

}  // namespace

int RunReplay(const ReplayOptions& o, runtime::ShutdownSignals& signals) {
  const std::filesystem::path path(o.recording);
  // A directory or an MCAP file; an MCAP file is read and checked whole here,
  // before anything is published.
  RecordingReader recording(path);
  std::vector<const TopicSpec*> specs;
  if (o.topics.empty()) {
    if (recording.is_mcap()) {
      for (const TopicSpec& t : ProjectTopics()) {
        if (!recording.Samples(std::string(t.name)).empty()) specs.push_back(&t);
      }
    } else {
      for (const Json& t : recording.index().value("topics", Json::array())) {
        const TopicSpec* spec = FindProjectTopic(t.value("name", ""));
        if (spec != nullptr) specs.push_back(spec);
      }
    }
  } else {
    specs = SelectTopics(o.topics);
  }
  std::vector<const std::vector<RecordedSample>*> samples;
  for (const TopicSpec* spec : specs)
    samples.push_back(&recording.Samples(std::string(spec->name)));
  // One clock for the whole replay: the source timestamps only if every
  // sample has one (an MCAP file keeps none of the samples', only of the
  // state changes; mixing the two clocks would misorder and stall the replay).
  bool by_source = o.clock == "source";
  for (const auto* list : samples) {
    for (const RecordedSample& s : *list) by_source = by_source && s.source_timestamp_ns > 0;
  }
  if (o.clock == "source" && !by_source && !o.quiet) {
    std::fprintf(stderr,
                 "formation_spy replay: %s has no source timestamps%s: ordered and paced by "
                 "reception time (--clock reception)\n",
                 path.string().c_str(), recording.is_mcap() ? " (MCAP)" : "");
  }

  Session session(o.dds, signals);
  // One writer per topic, except robot_output: one per recorded robot, as in
  // the run (a robot_node counts its peers' writers at start-up).
  std::vector<std::unique_ptr<Publisher>> publishers;
  std::map<std::pair<std::size_t, int>, std::size_t> robot_writer;  // (topic, robot) -> publisher
  std::vector<Event> events;
  const auto lease = Seconds(o.lease_s);
  std::set<int> replayed_robots;
  std::vector<const RecordedSample*> skipped_outputs;
  if (o.lockstep && o.skip_robots.empty()) throw SpyError(kUsage, "--lockstep needs --skip-robot");
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const bool per_robot = specs[i]->name == tp::kRobotOutputTopic;
    std::size_t shared = 0;
    if (!per_robot) {
      shared = publishers.size();
      publishers.push_back(MakePublisher(session.participant(), *specs[i], lease));
    }
    for (const RecordedSample& s : *samples[i]) {
      if (Skipped(o, *specs[i], s)) {
        if (per_robot && s.valid) skipped_outputs.push_back(&s);
        continue;
      }
      std::size_t target = shared;
      if (per_robot) {
        const int id = s.data.value("robot_id", -1);
        auto [it, added] = robot_writer.try_emplace({i, id}, publishers.size());
        if (added) publishers.push_back(MakePublisher(session.participant(), *specs[i], lease));
        target = it->second;
        replayed_robots.insert(id);
      }
      events.push_back({by_source ? s.source_timestamp_ns : std::llround(s.t_s * 1e9), target, &s});
    }
  }
  auto by_time = [](const Event& a, const Event& b) { return a.t_ns < b.t_ns; };
  std::stable_sort(events.begin(), events.end(), by_time);
  // Reception times only: in a lockstep run the robots' outputs of step k
  // came after the world's tick k and before its tick k+1 (it waits for
  // them), but the recorder takes a batch topic by topic (several ticks, then
  // several outputs of each robot), and a robot_node reader keeps only the
  // last two outputs of a peer; so an output of step k is moved to just after
  // the first tick k, or just before the first tick k+1. Source timestamps
  // are replayed as they are (they have this order in a lockstep run, and a
  // real-time run's late outputs stay late).
  std::map<long long, long long> first_tick_ns;  // step -> time of its first tick
  for (const Event& e : events) {
    if (by_source) break;
    if (e.sample->valid && publishers[e.topic]->spec().name == tp::kWorldTickTopic)
      first_tick_ns.try_emplace(e.sample->data.value("step", -1LL), e.t_ns);
  }
  bool moved = false;
  for (Event& e : events) {
    if (!e.sample->valid || publishers[e.topic]->spec().name != tp::kRobotOutputTopic) continue;
    const long long step = e.sample->data.value("step", -1LL);
    const auto tick = first_tick_ns.find(step), next = first_tick_ns.find(step + 1);
    long long t = e.t_ns;
    if (tick != first_tick_ns.end()) t = std::max(t, tick->second + 1);
    if (next != first_tick_ns.end()) t = std::min(t, next->second - 1);
    if (t != e.t_ns) {
      e.t_ns = t;
      moved = true;
    }
  }
  // Reception times only: the set-up samples (the mission, the obstacles,
  // each node's announcement) were all written before tick 0 in the run (the
  // world publishes it once every robot has them), but a recorder that
  // joined late gets them as historical data, possibly after its first ticks
  // and outputs (seen: 45 ms after tick 0). The first sample of each is moved
  // to just before the first tick 0; --lockstep would otherwise wait at tick
  // 0 for a robot that cannot be ready without them. Later ones (a restarted
  // planner's announcement, a new mission) keep their place.
  if (!by_source && first_tick_ns.count(0)) {
    const long long tick0 = first_tick_ns.at(0);
    std::set<std::string> seen;  // topic, and the node for announcements
    for (Event& e : events) {
      const std::string_view topic = publishers[e.topic]->spec().name;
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
  }
  if (moved) std::stable_sort(events.begin(), events.end(), by_time);
  if (events.empty())
    throw SpyError(kFailure,
                   path.string() + ": nothing to replay (no samples of the selected topics)");
  // Stand-ins for the readers of robot_output of the world and of every
  // replayed robot, so that a robot_node started for a skipped robot finds
  // the readers it waits for at start-up (world + peers + itself).
  std::vector<std::unique_ptr<Tap>> stand_ins;
  std::unique_ptr<Referee> referee;
  std::unique_ptr<dds::ReadCondition> referee_condition;
  if (!o.skip_robots.empty()) {
    for (std::size_t n = 0; n < replayed_robots.size() + 1; ++n) {
      // The first is reliable: with --lockstep it is the referee's reader.
      stand_ins.push_back(
          MakeTap(session.participant(), *FindProjectTopic(tp::kRobotOutputTopic), n > 0));
    }
  }
  if (o.lockstep) {
    referee = std::make_unique<Referee>(*stand_ins.front(), o.skip_robots);
    for (const RecordedSample* s : skipped_outputs) {
      referee->Expect(s->data.value("robot_id", -1), s->data.value("step", -1LL), &s->data);
    }
    referee_condition = std::make_unique<dds::ReadCondition>(referee->reader(), DDS_ANY_STATE);
    session.waitset().Attach(*referee_condition, 1);
  }
  // --lockstep: before the first tick, the skipped robots' ready
  // announcements (they announce once matched with everything), as the world.
  std::unique_ptr<Tap> ready_reader;
  if (o.lockstep)
    ready_reader = MakeTap(session.participant(), *FindProjectTopic(tp::kReadyTopic), false);
  auto await_ready = [&] {
    std::set<std::string> missing;
    for (int id : o.skip_robots) missing.insert("robot_" + std::to_string(id));
    const Clock::time_point give_up = Clock::now() + Seconds(o.timeout_s);
    for (;;) {
      ready_reader->Take([&](const Json& r, bool valid, const dds_sample_info_t&) {
        if (valid && r.value("role", "") == "robot") missing.erase(r.value("node", ""));
      });
      if (missing.empty() || session.Stopped()) return;
      if (Clock::now() > give_up) {
        std::string names;
        for (const std::string& n : missing) names += (names.empty() ? "" : ", ") + n;
        throw SpyError(kNotFound, "--lockstep: " + names + " not ready on domain " +
                                      std::to_string(session.domain()) + " within " +
                                      std::to_string(o.timeout_s) +
                                      " s (start robot_node --id ... first)");
      }
      session.Wait(std::chrono::milliseconds(20));
    }
  };
  // --lockstep: waits until every skipped robot has answered `step`.
  const auto step_timeout = Seconds(20 * o.lease_s);
  const Json* tick_json = nullptr;  // the last tick written
  auto await_answers = [&](long long step) {
    const Clock::time_point give_up = Clock::now() + step_timeout;
    for (;;) {
      referee->Poll();
      const std::string missing = referee->Missing(step, *tick_json);
      if (missing.empty() || session.Stopped()) return;
      if (Clock::now() > give_up) {
        throw SpyError(kNotFound, "--lockstep: no output of step " + std::to_string(step) +
                                      " from " + missing + " within " +
                                      std::to_string(20 * o.lease_s) + " s (" + referee->Summary() +
                                      ")");
      }
      session.Wait(std::chrono::milliseconds(100));
    }
  };
  auto matched = [&] {
    uint32_t n = 0;
    for (const auto& p : publishers) n = std::max(n, p->MatchedRemoteReaders());
    return n;
  };
  if (o.min_readers > 0) {
    const Clock::time_point until = Clock::now() + Seconds(o.timeout_s);
    while (matched() < static_cast<uint32_t>(o.min_readers)) {
      if (session.Stopped()) return kInterrupted;
      if (Clock::now() >= until) {
        throw SpyError(kNotFound, "only " + std::to_string(matched()) + " of " +
                                      std::to_string(o.min_readers) +
                                      " readers matched on domain " +
                                      std::to_string(session.domain()) + " within " +
                                      std::to_string(o.timeout_s) + " s");
      }
      session.Wait(std::chrono::milliseconds(10));
    }
  }

  const Clock::time_point start = Clock::now();
  const long long t0 = events.front().t_ns;
  long long written = 0, disposed = 0, rejected = 0, last_tick = -1;
  for (const Event& e : events) {
    if (o.rate > 0) {
      const Clock::time_point due =
          start + Seconds(static_cast<double>(e.t_ns - t0) * 1e-9 / o.rate);
      while (Clock::now() < due) {
        if (session.Stopped()) break;
        std::this_thread::sleep_for(
            std::min<Clock::duration>(due - Clock::now(), std::chrono::milliseconds(50)));
      }
    }
    if (session.Stopped()) break;
    for (std::size_t n = referee ? 1 : 0; n < stand_ins.size(); ++n) {
      stand_ins[n]->Take([](const Json&, bool, const dds_sample_info_t&) {});
    }
    Publisher& p = *publishers[e.topic];
    if (referee && e.sample->valid && p.spec().name == tp::kWorldTickTopic) {
      if (last_tick < 0) await_ready();
      if (last_tick >= 0) await_answers(last_tick);  // as the world: outputs k before tick k+1
      last_tick = e.sample->data.value("step", -1LL);
      tick_json = &e.sample->data;
    }
    try {
      if (e.sample->valid) {
        p.Write(e.sample->data);
        ++written;
      } else if (p.spec().keyed) {
        p.Dispose(e.sample->data);
        ++disposed;
      }
    } catch (const dds::DdsError&) {
      throw;
    } catch (const SpyError&) {
      throw;
    } catch (const std::runtime_error& ex) {  // a sample that does not decode
      ++rejected;
      std::fprintf(stderr, "formation_spy replay: %s sample at t = %.6f s not replayed: %s\n",
                   std::string(p.spec().name).c_str(), e.sample->t_s, ex.what());
    }
  }
  if (referee && last_tick >= 0 && !session.Stopped()) await_answers(last_tick);
  const bool interrupted = session.Stopped();
  for (const auto& p : publishers) p->WaitForAcks(std::chrono::seconds(5));
  const Clock::time_point linger_until = Clock::now() + Seconds(o.linger_s);
  while (!session.Stopped() && Clock::now() < linger_until)
    session.Wait(std::chrono::milliseconds(50));
  if (!o.quiet) {
    std::fprintf(stderr,
                 "formation_spy replay: %lld samples written, %lld disposes, %lld rejected, in "
                 "%.3f s on domain %d%s\n",
                 written, disposed, rejected,
                 std::chrono::duration<double>(Clock::now() - start).count(), session.domain(),
                 interrupted ? " (interrupted)" : "");
  }
  if (interrupted) return kInterrupted;
  if (referee) {
    referee->Poll();
    std::fprintf(stderr, "formation_spy replay --lockstep: %s\n", referee->Summary().c_str());
    if (referee->different() > 0) {
      throw SpyError(kFailure,
                     "outputs differ from the recording; first: " + referee->first_difference());
    }
  }
  return rejected > 0 ? kFailure : kOk;
}

}  // namespace formation::spy
