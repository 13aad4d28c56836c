// formation_spy echo: samples of one project topic as JSON lines.
#include <chrono>
#include <cstdio>
#include <map>
#include <set>

#include "commands.hpp"
#include "discovery.hpp"
#include "project_topics.hpp"

namespace formation::spy {
namespace runtime = formation::runtime;
namespace dds = formation::dds;
using Clock = std::chrono::steady_clock;

void AddEchoOptions(CLI::App& app, EchoOptions& o) {
  app.add_option("topic", o.topic,
                 "topic name, e.g. formation/robot_output (" + ProjectTopicNames() + ")")
      ->required();
  AddDdsOptions(app, o.dds);
  app.add_option("--robot", o.robot,
                 "only this robot: robot_output/ready samples of that robot_id, world_tick samples "
                 "reduced to that robot's pose")
      ->check(CLI::NonNegativeNumber)
      ->each([&o](const std::string&) { o.robot_set = true; });
  app.add_option("--rate", o.rate_hz,
                 "print at most this many samples per second per instance (per robot for "
                 "robot_output); the others are dropped (default: all)")
      ->check(CLI::PositiveNumber);
  app.add_option("--count", o.count, "exit 0 after printing this many samples (default: no limit)")
      ->check(CLI::PositiveNumber);
  app.add_option("--timeout", o.timeout_s,
                 "how long to wait for the topic to appear (a matched writer) [s] (default 10)")
      ->check(CLI::Range(0.05, 1e6));
  app.add_flag("--best-effort", o.best_effort,
               "read world_tick/robot_output best-effort: never acknowledges, so it cannot hold a "
               "writer back, but may miss samples (transient-local topics stay reliable)");
  app.add_flag("--states", o.states,
               "also print instance state changes (disposed / no_writers) as {key fields, "
               "\"instance_state\", \"source_timestamp_ns\"}");
}

namespace {

const char* StateName(dds_instance_state_t s) {
  switch (s) {
    case DDS_IST_ALIVE:
      return "alive";
    case DDS_IST_NOT_ALIVE_DISPOSED:
      return "disposed";
    case DDS_IST_NOT_ALIVE_NO_WRITERS:
      return "no_writers";
  }
  return "?";
}

/// Waits for endpoints of a topic the spy cannot decode (or of a project
/// topic with a foreign type) and explains. Returns the exit code.
int ReportForeign(Session& session, Discovery& discovery, const std::string& topic,
                  const TopicSpec* spec, Clock::time_point until) {
  for (dds_entity_t c : discovery.Conditions()) session.waitset().Attach(c, 1);
  Clock::time_point found_at{};
  for (;;) {
    if (session.Stopped()) return kInterrupted;
    discovery.Poll();
    const auto eps = discovery.TopicEndpoints(topic);
    const Clock::time_point now = Clock::now();
    if (!eps.empty() && found_at == Clock::time_point{}) found_at = now;
    // Once found, listen a little longer so every endpoint is counted.
    if ((found_at != Clock::time_point{} && now - found_at > std::chrono::milliseconds(300)) ||
        (now >= until)) {
      if (eps.empty()) {
        throw SpyError(kNotFound,
                       "topic '" + topic + "' not found on domain " +
                           std::to_string(session.domain()) +
                           " (no writer or reader within the timeout; is the run on this domain? "
                           "run_scenario.sh prints its domain)");
      }
      std::map<std::string, std::pair<int, int>> types;  // type -> writers, readers
      for (const EndpointInfo* e : eps)
        (e->writer ? types[e->type].first : types[e->type].second)++;
      std::string list;
      for (const auto& [type, wr] : types) {
        list += (list.empty() ? "" : "; ") +
                ("type '" + type + "' (" + std::to_string(wr.first) + " writer" +
                 (wr.first == 1 ? "" : "s") + ", " + std::to_string(wr.second) + " reader" +
                 (wr.second == 1 ? "" : "s") + ")");
      }
      std::string why;
      if (spec == nullptr) {
        why = "formation_spy decodes only the project's topics (" + ProjectTopicNames() + ")";
      } else {
        why = "formation_spy decodes '" + topic + "' only with type '" +
              std::string(spec->type_name) + "'; endpoints of another type never match";
      }
      throw SpyError(kUndecodable, "topic '" + topic + "' is on domain " +
                                       std::to_string(session.domain()) + " with " + list +
                                       ", but its samples cannot be decoded: " + why);
    }
    session.Wait(std::chrono::milliseconds(50));
  }
}

}  // namespace

int RunEcho(const EchoOptions& o, runtime::ShutdownSignals& signals) {
  const TopicSpec* spec = FindProjectTopic(o.topic);
  if (spec != nullptr && o.robot_set && !spec->has_robot_id) {
    throw SpyError(kUsage, "--robot: samples of '" + o.topic + "' carry no robot id");
  }
  Session session(o.dds, signals);
  Discovery discovery(session.participant());
  const Clock::time_point until = Clock::now() + Seconds(o.timeout_s);
  if (spec == nullptr) return ReportForeign(session, discovery, o.topic, nullptr, until);

  std::unique_ptr<Tap> tap = MakeTap(session.participant(), *spec, o.best_effort);
  dds::ReadCondition condition(tap->reader(), DDS_ANY_STATE);
  session.waitset().Attach(condition, 1);
  const std::string robot_node = "robot_" + std::to_string(o.robot);
  const auto min_gap = o.rate_hz > 0 ? Seconds(1.0 / o.rate_hz) : dds::Duration::zero();
  std::map<dds_instance_handle_t, Clock::time_point> last_printed;
  long long printed = 0;
  bool matched_once = false;

  auto on_sample = [&](const Json& sample, bool valid, const dds_sample_info_t& info) {
    if (o.count > 0 && printed >= o.count) return;
    if (!valid && !o.states) return;
    Json line = sample;
    if (o.robot_set) {
      if (spec->name == "formation/world_tick") {
        if (!valid) return;
        Json kept = Json::array();
        for (const Json& r : sample["robots"]) {
          if (r["robot_id"] == o.robot) kept.push_back(r);
        }
        if (kept.empty()) return;
        line["robots"] = kept;
        Json relayed = Json::array();  // exchange relay: its state of step k-1
        for (const Json& r : sample["relayed"]) {
          if (r["robot_id"] == o.robot) relayed.push_back(r);
        }
        line["relayed"] = relayed;
      } else if (sample.contains("robot_id")) {
        if (sample["robot_id"] != o.robot) return;
      } else if (sample.contains("node")) {  // a ready state change: key only
        if (sample["node"] != robot_node) return;
      }
    }
    if (o.rate_hz > 0) {
      const Clock::time_point now = Clock::now();
      auto it = last_printed.find(info.instance_handle);
      if (it != last_printed.end() && now - it->second < min_gap) return;
      last_printed[info.instance_handle] = now;
    }
    if (!valid) line["instance_state"] = StateName(info.instance_state);
    line["source_timestamp_ns"] = info.source_timestamp;
    PrintLine(line.dump());
    ++printed;
  };

  for (;;) {
    const std::size_t taken = tap->Take(on_sample);
    if (o.count > 0 && printed >= o.count) return kOk;
    const uint32_t writers = tap->MatchedWriters();
    if (writers > 0 || taken > 0) matched_once = true;
    if (session.Stopped()) return (o.count > 0) ? kInterrupted : kOk;
    if (matched_once && writers == 0) {
      tap->Take(on_sample);  // what arrived with the goodbye
      if (o.count > 0 && printed < o.count) {
        throw SpyError(kNotFound, "every writer of '" + o.topic + "' has left after " +
                                      std::to_string(printed) + " of " + std::to_string(o.count) +
                                      " samples");
      }
      return kOk;
    }
    if (!matched_once && Clock::now() >= until) {
      discovery.Poll();
      bool foreign = false;
      for (const EndpointInfo* e : discovery.TopicEndpoints(o.topic))
        foreign = foreign || e->type != spec->type_name;
      if (foreign) return ReportForeign(session, discovery, o.topic, spec, Clock::now());
      throw SpyError(kNotFound,
                     "no writer of '" + o.topic + "' on domain " +
                         std::to_string(session.domain()) + " within " +
                         std::to_string(o.timeout_s) +
                         " s (is the run on this domain? run_scenario.sh prints its domain)");
    }
    session.Wait(std::chrono::milliseconds(100));
  }
}

}  // namespace formation::spy
