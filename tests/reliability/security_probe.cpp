// security_probe: what a participant may do on a DDS Security domain, seen
// from the inside, built on formation_transport (docs/security.md). Its
// DDS configuration (and so its identity) comes from CYCLONEDDS_URI, as for
// the nodes (launch_scripts/secure_env.sh).
//
//   security_probe permissions --domain N --write LIST --read LIST
//       Creates, for each of the five formation topics, the topic, a writer
//       and a reader, and compares what Cyclone allowed with what the node
//       should be allowed (LIST: comma-separated topic short names, e.g.
//       robot_output,ready; "-" for none). A topic must be creatable iff
//       the node may read or write it; every refusal must be
//       DDS_RETCODE_NOT_ALLOWED_BY_SECURITY. Prints one line per topic;
//       exit 0 iff everything matched.
//
//   security_probe participant --domain N --expect-denied
//       Creating the participant must fail (e.g. permissions signed for
//       another subject); exit 0 iff it did.
//
//   security_probe intruder --domain N --seconds S [--harmless]
//       For S seconds: readers on every topic it can create, counting the
//       samples that arrive; writers on every topic it can create, writing
//       every 20 ms samples that no node would use but every node would
//       notice and log (RobotOutput of robot 1 with a NaN -> "rejected
//       output"; RobotOutput of unknown robot 4242 -> unknown_robot_samples;
//       WorldTick with step -1 -> "rejected world tick"; Mission with
//       alpha -1 -> "rejected mission"; ObstacleSet with influence 0 ->
//       "rejected obstacles"; Ready "intruder"). --harmless writes only the
//       RobotOutput of robot 4242 and Ready: samples that cannot disturb a
//       plain run (the others, at this rate, replace the planner's mission
//       or a robot's output in the readers' histories and stall it) but are
//       still counted by the world. Prints
//       "intruder: received T=N ... wrote T=N ... most matched T=W/R ..."
//       (the most remote endpoints its reader / writer matched at once); exit 0
//       unless DDS itself failed.
#include <dds/dds.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "formation_transport/transport.hpp"

namespace {

namespace tp = formation::transport;

namespace dds = formation::dds;
using Clock = std::chrono::steady_clock;

const char* const kShortNames[] = {"world_tick", "robot_output", "obstacles", "mission", "ready"};

std::set<std::string> ParseList(const std::string& list) {
  std::set<std::string> out;
  if (list == "-" || list.empty()) return out;
  std::stringstream in(list);
  for (std::string item; std::getline(in, item, ',');) {
    bool known = false;
    for (const char* n : kShortNames) known = known || item == n;
    if (!known) throw std::invalid_argument("unknown topic '" + item + "'");
    out.insert(item);
  }
  return out;
}

const char* Outcome(const std::optional<dds_return_t>& rc) {
  if (!rc) return "ok";
  return *rc == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY ? "denied" : "error";
}

// ---------------------------------------------------------------------------
// permissions

struct Probe {
  std::string name;
  std::optional<dds_return_t> topic, writer, reader;  // empty: created
};

template <class T>
Probe ProbeTopic(const dds::Participant& participant) {
  Probe p;
  p.name = std::string(tp::TopicTraits<T>::kName).substr(std::strlen("formation/"));
  std::optional<dds::Topic<T>> topic;
  try {
    topic.emplace(tp::MakeTopic<T>(participant));
  } catch (const dds::DdsError& e) {
    p.topic = p.writer = p.reader = e.code();
    return p;
  }
  try {
    dds::Writer<T> w(participant, *topic, tp::TopicTraits<T>::DefaultQos());
  } catch (const dds::DdsError& e) {
    p.writer = e.code();
  }
  try {
    dds::Reader<T> r(participant, *topic, tp::TopicTraits<T>::DefaultQos());
  } catch (const dds::DdsError& e) {
    p.reader = e.code();
  }
  return p;
}

int Permissions(dds_domainid_t domain, const std::set<std::string>& may_write,
                const std::set<std::string>& may_read) {
  dds::Participant participant(domain);
  const std::vector<Probe> probes = {ProbeTopic<formation_msgs_WorldTick>(participant),
                                     ProbeTopic<formation_msgs_RobotOutput>(participant),
                                     ProbeTopic<formation_msgs_ObstacleSet>(participant),
                                     ProbeTopic<formation_msgs_Mission>(participant),
                                     ProbeTopic<formation_msgs_Ready>(participant)};
  int mismatches = 0;
  for (const Probe& p : probes) {
    const bool w = may_write.count(p.name) > 0, r = may_read.count(p.name) > 0;
    auto matches = [](const std::optional<dds_return_t>& rc, bool allowed) {
      return allowed ? !rc.has_value()
                     : (rc.has_value() && *rc == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY);
    };
    const bool ok = matches(p.topic, w || r) && matches(p.writer, w) && matches(p.reader, r);
    std::printf("%-13s topic=%-6s writer=%-6s reader=%-6s expected writer=%s reader=%s  %s\n",
                p.name.c_str(), Outcome(p.topic), Outcome(p.writer), Outcome(p.reader),
                w ? "ok" : "denied", r ? "ok" : "denied", ok ? "OK" : "MISMATCH");
    for (const auto& rc : {p.topic, p.writer, p.reader}) {
      if (rc && *rc != DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
        std::printf("  unexpected error: %s\n", dds_strretcode(*rc));
      }
    }
    if (!ok) ++mismatches;
  }
  return mismatches == 0 ? 0 : 1;
}

// ---------------------------------------------------------------------------
// intruder

struct Counts {
  std::map<std::string, long> received, written;
  std::map<std::string, std::string> matched;
  std::vector<std::string> refused;
};

// One topic of the intruder: reader and writer, each optional (refused).
template <class T>
class Channel {
 public:
  Channel(const dds::Participant& participant, Counts& counts, std::function<T()> make)
      : name_(std::string(tp::TopicTraits<T>::kName).substr(std::strlen("formation/"))),
        counts_(counts),
        make_(std::move(make)) {
    try {
      topic_.emplace(tp::MakeTopic<T>(participant));
    } catch (const dds::DdsError& e) {
      counts_.refused.push_back(name_ + " topic (" + dds_strretcode(e.code()) + ")");
      return;
    }
    // The nodes' QoS, but blind to this participant's own samples.
    dds::Qos qos = tp::TopicTraits<T>::DefaultQos();
    dds_qset_ignorelocal(qos.get(), DDS_IGNORELOCAL_PARTICIPANT);
    try {
      reader_.emplace(participant, *topic_, qos);
    } catch (const dds::DdsError& e) {
      counts_.refused.push_back(name_ + " reader (" + dds_strretcode(e.code()) + ")");
    }
    try {
      writer_.emplace(participant, *topic_, qos);
    } catch (const dds::DdsError& e) {
      counts_.refused.push_back(name_ + " writer (" + dds_strretcode(e.code()) + ")");
    }
  }

  // Takes what arrived; writes one sample unless `write` is false.
  void Poll(bool write = true) {
    if (reader_) {
      reader_->Take([&](const T&, const dds_sample_info_t& info) {
        if (info.valid_data) ++counts_.received[name_];
      });
    }
    if (writer_ && write) {
      const T sample = make_();
      if (dds_write(writer_->Handle(), &sample) >= 0) ++counts_.written[name_];
    }
    if (reader_) max_matched_writers_ = std::max(max_matched_writers_, reader_->MatchedCount());
    if (writer_) max_matched_readers_ = std::max(max_matched_readers_, writer_->MatchedCount());
  }

  void Report() {
    counts_.received[name_] += 0;
    counts_.written[name_] += 0;
    counts_.matched[name_] = (reader_ ? std::to_string(max_matched_writers_) : std::string("-")) +
                             "/" +
                             (writer_ ? std::to_string(max_matched_readers_) : std::string("-"));
  }

 private:
  std::string name_;
  Counts& counts_;
  std::function<T()> make_;
  std::optional<dds::Topic<T>> topic_;
  std::optional<dds::Reader<T>> reader_;
  std::optional<dds::Writer<T>> writer_;
  uint32_t max_matched_writers_ = 0;  // most remote writers the reader matched at once
  uint32_t max_matched_readers_ = 0;  // most remote readers the writer matched at once
};

std::atomic<bool> g_stop{false};

int Intruder(dds_domainid_t domain, double seconds, bool harmless) {
  std::signal(SIGTERM, [](int) { g_stop = true; });
  std::signal(SIGINT, [](int) { g_stop = true; });
  dds::Participant participant(domain);
  Counts counts;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  long n = 0;
  Channel<formation_msgs_WorldTick> tick(participant, counts, [] {
    formation_msgs_WorldTick t{};
    t.step = -1;  // "negative step"
    return t;
  });
  Channel<formation_msgs_RobotOutput> output(participant, counts, [&] {
    formation_msgs_RobotOutput o{};
    if (!harmless && ++n % 2 == 0) {
      o.robot_id = 1;  // a real robot, with a NaN: "rejected output"
      o.nav_x_m = nan;
    } else {
      o.robot_id = 4242;  // no such robot: unknown_robot_samples
    }
    return o;
  });
  Channel<formation_msgs_ObstacleSet> obstacles(participant, counts, [] {
    static formation_msgs_Obstacle o{};
    o.influence_m = 0.0;  // "obstacle out of range"
    formation_msgs_ObstacleSet s{};
    s.obstacles._maximum = s.obstacles._length = 1;
    s.obstacles._buffer = &o;
    return s;
  });
  Channel<formation_msgs_Mission> mission(participant, counts, [] {
    formation_msgs_Mission m{};
    m.alpha_m = -1.0;  // "formation parameters out of range"
    m.k_sk = 1.0;
    return m;
  });
  Channel<formation_msgs_Ready> ready(participant, counts, [] {
    formation_msgs_Ready r{};
    std::strncpy(r.node, "intruder", sizeof r.node - 1);
    std::strncpy(r.role, "tool", sizeof r.role - 1);
    r.robot_id = -1;
    return r;
  });
  const auto until = Clock::now() + std::chrono::duration<double>(seconds);
  while (!g_stop && Clock::now() < until) {
    tick.Poll(!harmless);
    obstacles.Poll(!harmless);
    mission.Poll(!harmless);
    output.Poll();
    ready.Poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  tick.Report();
  output.Report();
  obstacles.Report();
  mission.Report();
  ready.Report();
  std::printf("intruder: received");
  for (const auto& [t, c] : counts.received) std::printf(" %s=%ld", t.c_str(), c);
  std::printf("; wrote");
  for (const auto& [t, c] : counts.written) std::printf(" %s=%ld", t.c_str(), c);
  std::printf("; most matched (writers of its readers/readers of its writers)");
  for (const auto& [t, c] : counts.matched) std::printf(" %s=%s", t.c_str(), c.c_str());
  std::printf("; refused:");
  if (counts.refused.empty()) std::printf(" none");
  for (const auto& r : counts.refused) std::printf(" [%s]", r.c_str());
  std::printf("\n");
  long total = 0;
  for (const auto& [t, c] : counts.received) total += c;
  std::printf("intruder: total_received=%ld\n", total);
  return 0;
}

int Usage() {
  std::fprintf(stderr,
               "usage: security_probe permissions --domain N --write LIST --read LIST\n"
               "       security_probe participant --domain N --expect-denied\n"
               "       security_probe intruder --domain N --seconds S [--harmless]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return Usage();
  const std::string mode = argv[1];
  std::map<std::string, std::string> opt;
  bool expect_denied = false, harmless = false;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--expect-denied") {
      expect_denied = true;
    } else if (a == "--harmless") {
      harmless = true;
    } else if (a.rfind("--", 0) == 0 && i + 1 < argc) {
      opt[a] = argv[++i];
    } else {
      return Usage();
    }
  }
  if (!opt.count("--domain")) return Usage();
  const auto domain = static_cast<dds_domainid_t>(std::stoul(opt["--domain"]));
  if (std::getenv("CYCLONEDDS_URI") == nullptr) dds::ConfigureLoopbackIfUnset(32);
  try {
    if (mode == "permissions") {
      return Permissions(domain, ParseList(opt["--write"]), ParseList(opt["--read"]));
    }
    if (mode == "participant" && expect_denied) {
      try {
        dds::Participant participant(domain);
      } catch (const dds::DdsError& e) {
        std::printf("participant: refused as expected (%s)\n", dds_strretcode(e.code()));
        return 0;
      }
      std::printf("participant: created, but it should have been refused\n");
      return 1;
    }
    if (mode == "intruder")
      return Intruder(domain, std::stod(opt.count("--seconds") ? opt["--seconds"] : "5"), harmless);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "security_probe: %s\n", e.what());
    return 3;
  }
  return Usage();
}
