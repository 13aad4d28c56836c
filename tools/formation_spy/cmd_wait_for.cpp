// formation_spy wait-for N: exits 0 once N robot processes are alive.
//
// Neither mode creates a reader or writer on the per-step topics, so waiting
// for a run never changes the matched counts the nodes wait for at start-up.
#include <chrono>
#include <cstdio>
#include <map>
#include <set>

#include "commands.hpp"
#include "discovery.hpp"
#include "formation_transport/topics.hpp"
#include "project_topics.hpp"

namespace formation::spy {
namespace tp = formation::transport;
namespace runtime = formation::runtime;
namespace dds = formation::dds;
using Clock = std::chrono::steady_clock;

void AddWaitForOptions(CLI::App& app, WaitForOptions& o) {
  app.add_option("count", o.count, "number of robot processes to wait for")
      ->required()
      ->check(CLI::PositiveNumber);
  AddDdsOptions(app, o.dds);
  app.add_option("--timeout", o.timeout_s, "give up after this long [s] (default 30; exit 3)")
      ->check(CLI::Range(0.05, 1e6));
  app.add_option("--by", o.by,
                 "ready: robots that announced themselves on formation/ready (their start-up "
                 "matching is done) and whose participant is alive (default); writers: "
                 "processes with a writer on formation/robot_output (seen in discovery: up as "
                 "soon as the robot_node has created its endpoints)")
      ->check(CLI::IsMember({"ready", "writers"}));
  app.add_flag("-q,--quiet", o.quiet, "no progress lines on stderr");
}

namespace {

struct Robot {
  std::string name;         ///< "robot_3" or the process description
  std::string participant;  ///< GUID of its participant
  std::string where;        ///< "robot_node[123]@host"
};

}  // namespace

int RunWaitFor(const WaitForOptions& o, runtime::ShutdownSignals& signals) {
  Session session(o.dds, signals);
  Discovery discovery(session.participant());
  for (dds_entity_t c : discovery.Conditions()) session.waitset().Attach(c, 1);
  std::unique_ptr<Tap> ready;
  std::unique_ptr<dds::ReadCondition> ready_condition;
  // node name -> the announcing writer (looked up each time: a writer that is
  // no longer matched, or whose participant is gone, does not count)
  std::map<std::string, dds_instance_handle_t> announced;
  if (o.by == "ready") {
    ready = MakeTap(session.participant(), *FindProjectTopic(tp::kReadyTopic), false);
    ready_condition = std::make_unique<dds::ReadCondition>(ready->reader(), DDS_ANY_STATE);
    session.waitset().Attach(*ready_condition, 2);
  }
  const Clock::time_point start = Clock::now();
  const Clock::time_point until = start + Seconds(o.timeout_s);
  std::string last_progress;

  for (;;) {
    discovery.Poll();
    if (ready) {
      ready->Take([&](const Json& s, bool valid, const dds_sample_info_t& info) {
        const std::string node = s.value("node", "");
        if (info.instance_state != DDS_IST_ALIVE) {
          announced.erase(node);
          return;
        }
        if (!valid || s.value("role", "") != "robot") return;
        announced[node] = info.publication_handle;
      });
    }
    std::vector<Robot> alive;
    if (ready) {
      for (const auto& [node, writer] : announced) {
        dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(ready->reader(), writer);
        if (e == nullptr) continue;  // its writer is gone
        const std::string participant = GuidString(e->participant_key);
        dds_builtintopic_free_endpoint(e);
        if (!discovery.participants().count(participant)) continue;  // its process is gone
        alive.push_back({node, participant, discovery.Describe(participant)});
      }
    } else {
      std::set<std::string> seen;
      for (const EndpointInfo* e : discovery.TopicEndpoints(std::string(tp::kRobotOutputTopic))) {
        if (!e->writer || !seen.insert(e->participant_key).second) continue;
        const std::string where = discovery.Describe(e->participant_key);
        alive.push_back({where, e->participant_key, where});
      }
    }
    std::string names;
    for (const Robot& r : alive) names += (names.empty() ? "" : ", ") + r.name;
    const std::string progress = std::to_string(alive.size()) + " of " + std::to_string(o.count) +
                                 " robots alive" + (names.empty() ? "" : " (" + names + ")");
    if (static_cast<int>(alive.size()) >= o.count) {
      std::string out =
          std::to_string(alive.size()) + " robots alive after " +
          std::to_string(std::chrono::duration<double>(Clock::now() - start).count()).substr(0, 5) +
          " s:";
      for (const Robot& r : alive)
        out += "\n  " + r.name + (r.where != r.name ? "  " + r.where : "");
      PrintLine(out);
      return kOk;
    }
    if (!o.quiet && progress != last_progress) {
      std::fprintf(stderr, "formation_spy wait-for: %s\n", progress.c_str());
      last_progress = progress;
    }
    if (session.Stopped()) {
      std::fprintf(stderr, "formation_spy wait-for: interrupted: %s\n", progress.c_str());
      return kInterrupted;
    }
    if (Clock::now() >= until) {
      throw SpyError(kNotFound, "timed out after " + std::to_string(o.timeout_s).substr(0, 6) +
                                    " s on domain " + std::to_string(session.domain()) + ": " +
                                    progress);
    }
    session.Wait(std::chrono::milliseconds(100));
  }
}

}  // namespace formation::spy
