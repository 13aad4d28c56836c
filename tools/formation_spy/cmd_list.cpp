// formation_spy list: participants and topics of a domain, from the built-in
// topics (any DDS application, not only this project's).
#include <algorithm>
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

void AddListOptions(CLI::App& app, ListOptions& o) {
  AddDdsOptions(app, o.dds);
  app.add_option("--timeout", o.timeout_s,
                 "how long to listen to discovery before printing [s] (default 1; loopback "
                 "discovery takes well under 0.5 s, give more across hosts)")
      ->check(CLI::Range(0.05, 3600.0));
  app.add_flag("--json", o.json, "one JSON document on stdout instead of the tables");
  app.add_flag("--include-self", o.include_self, "also list formation_spy's own participant");
}

namespace {

std::string Pad(std::string s, std::size_t width) {
  if (s.size() < width) s.append(width - s.size(), ' ');
  return s;
}

Json EndpointJson(const Discovery& d, const EndpointInfo& e) {
  Json j;
  j["key"] = e.key;
  j["participant_key"] = e.participant_key;
  auto it = d.participants().find(e.participant_key);
  if (it != d.participants().end()) {
    j["host"] = it->second.host;
    j["process"] = it->second.process;
    j["pid"] = it->second.pid ? Json(*it->second.pid) : Json(nullptr);
  }
  j["type"] = e.type;
  j["qos"] = QosJson(e.qos.get());
  return j;
}

}  // namespace

int RunList(const ListOptions& o, runtime::ShutdownSignals& signals) {
  Session session(o.dds, signals);
  Discovery discovery(session.participant());
  for (dds_entity_t c : discovery.Conditions()) session.waitset().Attach(c, 1);
  const auto start = std::chrono::steady_clock::now();
  const auto until = start + Seconds(o.timeout_s);
  while (std::chrono::steady_clock::now() < until) {
    if (session.Stopped()) return kInterrupted;
    discovery.Poll();
    session.Wait(
        std::chrono::duration_cast<dds::Duration>(until - std::chrono::steady_clock::now()));
  }
  discovery.Poll();

  // Participants, sorted by process name and pid; endpoints grouped by topic.
  std::vector<const ParticipantInfo*> parts;
  for (const auto& [key, p] : discovery.participants()) {
    if (key == discovery.SelfKey() && !o.include_self) continue;
    parts.push_back(&p);
  }
  std::sort(parts.begin(), parts.end(), [](const ParticipantInfo* a, const ParticipantInfo* b) {
    return std::tie(a->host, a->process, a->pid, a->key) <
           std::tie(b->host, b->process, b->pid, b->key);
  });
  std::map<std::string, std::vector<const EndpointInfo*>> topics;
  for (const auto& [key, e] : discovery.endpoints()) {
    if (e.participant_key == discovery.SelfKey() && !o.include_self) continue;
    topics[e.topic].push_back(&e);
  }
  for (auto& [name, eps] : topics) {
    std::stable_sort(eps.begin(), eps.end(), [&](const EndpointInfo* a, const EndpointInfo* b) {
      if (a->writer != b->writer) return a->writer;
      return discovery.Describe(a->participant_key) < discovery.Describe(b->participant_key);
    });
  }

  if (o.json) {
    Json doc;
    doc["domain"] = o.dds.domain;
    doc["discovery_s"] = o.timeout_s;
    doc["self_key"] = discovery.SelfKey();
    Json jp = Json::array();
    for (const ParticipantInfo* p : parts) {
      Json j;
      j["key"] = p->key;
      j["host"] = p->host;
      j["process"] = p->process;
      j["pid"] = p->pid ? Json(*p->pid) : Json(nullptr);
      j["properties"] = p->properties;
      jp.push_back(j);
    }
    doc["participants"] = jp;
    Json jt = Json::array();
    for (const auto& [name, eps] : topics) {
      Json t;
      t["name"] = name;
      std::set<std::string> types;
      for (const EndpointInfo* e : eps) types.insert(e->type);
      t["types"] = types;
      const TopicSpec* spec = FindProjectTopic(name);
      t["project_topic"] =
          spec != nullptr && types.size() == 1 && *types.begin() == spec->type_name;
      Json writers = Json::array(), readers = Json::array();
      for (const EndpointInfo* e : eps)
        (e->writer ? writers : readers).push_back(EndpointJson(discovery, *e));
      t["writers"] = writers;
      t["readers"] = readers;
      jt.push_back(t);
    }
    doc["topics"] = jt;
    PrintLine(doc.dump(2));
    return kOk;
  }

  std::string out;
  char line[512];
  std::snprintf(line, sizeof line,
                "domain %d: %zu participant%s, %zu topic%s (listened %.3g s)\n\n", o.dds.domain,
                parts.size(), parts.size() == 1 ? "" : "s", topics.size(),
                topics.size() == 1 ? "" : "s", o.timeout_s);
  out += line;
  if (!parts.empty()) {
    std::size_t wh = 4, wp = 7;
    for (const ParticipantInfo* p : parts) {
      wh = std::max(wh, p->host.size());
      wp = std::max(wp, p->process.size());
    }
    out += Pad("PARTICIPANT", 36) + "  " + Pad("HOST", wh) + "  " + Pad("PROCESS", wp) + "  PID\n";
    for (const ParticipantInfo* p : parts) {
      out += Pad(p->key, 36) + "  " + Pad(p->host.empty() ? "?" : p->host, wh) + "  " +
             Pad(p->process.empty() ? "?" : p->process, wp) + "  " +
             (p->pid ? std::to_string(*p->pid) : std::string("?")) +
             (p->key == discovery.SelfKey() ? "  (this formation_spy)" : "") + "\n";
    }
  }
  for (const auto& [name, eps] : topics) {
    std::set<std::string> types;
    std::size_t nw = 0, nr = 0;
    for (const EndpointInfo* e : eps) {
      types.insert(e->type);
      (e->writer ? nw : nr)++;
    }
    std::string type_list;
    for (const std::string& t : types) type_list += (type_list.empty() ? "" : ", ") + t;
    out += "\nTOPIC " + name + "  type " + type_list + "  (" + std::to_string(nw) + " writer" +
           (nw == 1 ? "" : "s") + ", " + std::to_string(nr) + " reader" + (nr == 1 ? "" : "s") +
           ")\n";
    if (types.size() > 1) out += "  warning: endpoints of different types never match each other\n";
    std::size_t wd = 0;
    for (const EndpointInfo* e : eps)
      wd = std::max(wd, discovery.Describe(e->participant_key).size());
    for (const EndpointInfo* e : eps) {
      out += std::string("  ") + (e->writer ? "writer  " : "reader  ") +
             Pad(discovery.Describe(e->participant_key), wd) + "  " + QosLine(e->qos.get()) +
             (types.size() > 1 ? "  [" + e->type + "]" : "") + "\n";
    }
  }
  if (!out.empty() && out.back() == '\n') out.pop_back();
  PrintLine(out);
  return kOk;
}

}  // namespace formation::spy
