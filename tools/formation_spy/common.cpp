#include "common.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "formation_dds/config.hpp"

namespace formation::spy {

void AddDdsOptions(CLI::App& app, DdsOptions& options) {
  if (const char* env = std::getenv("FORMATION_DDS_DOMAIN"); env != nullptr && *env != '\0') {
    options.domain = std::atoi(env);
  }
  app.add_option("--domain", options.domain,
                 "DDS domain id of the run (default: $FORMATION_DDS_DOMAIN or 0; run_scenario.sh "
                 "prints the one it picked)")
      ->check(CLI::Range(0, 230));
  app.add_option("--max-participants", options.max_participants,
                 "loopback configuration only: DDS processes that may share the domain on this "
                 "host (default 101, as transport/config/loopback.xml)")
      ->check(CLI::Range(1, dds::kMaxLoopbackParticipants));
}

void ConfigureDds(const DdsOptions& options) {
  dds::ConfigureLoopbackIfUnset(options.max_participants);
}

dds::Duration Seconds(double s) {
  if (!std::isfinite(s)) return dds::kInfinite;
  return std::chrono::duration_cast<dds::Duration>(std::chrono::duration<double>(s));
}

std::string GuidString(const dds_guid_t& guid) {
  char buf[40];
  std::snprintf(
      buf, sizeof buf, "%02x%02x%02x%02x:%02x%02x%02x%02x:%02x%02x%02x%02x:%02x%02x%02x%02x",
      guid.v[0], guid.v[1], guid.v[2], guid.v[3], guid.v[4], guid.v[5], guid.v[6], guid.v[7],
      guid.v[8], guid.v[9], guid.v[10], guid.v[11], guid.v[12], guid.v[13], guid.v[14], guid.v[15]);
  return buf;
}

std::string DurationText(dds_duration_t d) {
  if (d == DDS_INFINITY) return "infinite";
  if (d == 0) return "0";
  char buf[32];
  if (d % DDS_NSECS_IN_SEC == 0) {
    std::snprintf(buf, sizeof buf, "%llds", static_cast<long long>(d / DDS_NSECS_IN_SEC));
  } else if (d % DDS_NSECS_IN_MSEC == 0) {
    std::snprintf(buf, sizeof buf, "%lldms", static_cast<long long>(d / DDS_NSECS_IN_MSEC));
  } else if (d % DDS_NSECS_IN_USEC == 0) {
    std::snprintf(buf, sizeof buf, "%lldus", static_cast<long long>(d / DDS_NSECS_IN_USEC));
  } else {
    std::snprintf(buf, sizeof buf, "%lldns", static_cast<long long>(d));
  }
  return buf;
}

Json DurationJson(dds_duration_t d) {
  if (d == DDS_INFINITY) return "infinite";
  return static_cast<double>(d) / 1e9;
}

namespace {

const char* ReliabilityName(dds_reliability_kind_t k) {
  return k == DDS_RELIABILITY_RELIABLE ? "reliable" : "best_effort";
}
const char* DurabilityName(dds_durability_kind_t k) {
  switch (k) {
    case DDS_DURABILITY_VOLATILE:
      return "volatile";
    case DDS_DURABILITY_TRANSIENT_LOCAL:
      return "transient_local";
    case DDS_DURABILITY_TRANSIENT:
      return "transient";
    case DDS_DURABILITY_PERSISTENT:
      return "persistent";
  }
  return "?";
}
const char* HistoryName(dds_history_kind_t k) {
  return k == DDS_HISTORY_KEEP_ALL ? "keep_all" : "keep_last";
}
const char* LivelinessName(dds_liveliness_kind_t k) {
  switch (k) {
    case DDS_LIVELINESS_AUTOMATIC:
      return "automatic";
    case DDS_LIVELINESS_MANUAL_BY_PARTICIPANT:
      return "manual_by_participant";
    case DDS_LIVELINESS_MANUAL_BY_TOPIC:
      return "manual_by_topic";
  }
  return "?";
}

std::vector<std::string> Partitions(const dds_qos_t* qos) {
  std::vector<std::string> out;
  uint32_t n = 0;
  char** ps = nullptr;
  if (dds_qget_partition(qos, &n, &ps)) {
    for (uint32_t i = 0; i < n; ++i) {
      out.emplace_back(ps[i]);
      dds_free(ps[i]);
    }
    dds_free(ps);
  }
  return out;
}

}  // namespace

Json QosJson(const dds_qos_t* qos) {
  Json j = Json::object();
  if (qos == nullptr) return j;
  dds_reliability_kind_t rk;
  dds_duration_t blocking;
  if (dds_qget_reliability(qos, &rk, &blocking)) {
    j["reliability"] = {{"kind", ReliabilityName(rk)},
                        {"max_blocking_time_s", DurationJson(blocking)}};
  }
  dds_durability_kind_t dk;
  if (dds_qget_durability(qos, &dk)) j["durability"] = DurabilityName(dk);
  dds_history_kind_t hk;
  int32_t depth;
  if (dds_qget_history(qos, &hk, &depth)) {
    j["history"] = {{"kind", HistoryName(hk)}};
    if (hk == DDS_HISTORY_KEEP_LAST) j["history"]["depth"] = depth;
  }
  dds_liveliness_kind_t lk;
  dds_duration_t lease;
  if (dds_qget_liveliness(qos, &lk, &lease)) {
    j["liveliness"] = {{"kind", LivelinessName(lk)}, {"lease_duration_s", DurationJson(lease)}};
  }
  dds_duration_t deadline;
  if (dds_qget_deadline(qos, &deadline)) j["deadline_s"] = DurationJson(deadline);
  dds_ownership_kind_t ok;
  if (dds_qget_ownership(qos, &ok))
    j["ownership"] = ok == DDS_OWNERSHIP_EXCLUSIVE ? "exclusive" : "shared";
  const std::vector<std::string> parts = Partitions(qos);
  if (!parts.empty()) j["partitions"] = parts;
  return j;
}

std::string QosLine(const dds_qos_t* qos) {
  if (qos == nullptr) return "(no QoS)";
  std::string s;
  auto add = [&](const std::string& part) {
    if (!s.empty()) s += ' ';
    s += part;
  };
  dds_reliability_kind_t rk;
  dds_duration_t blocking;
  add(dds_qget_reliability(qos, &rk, &blocking) ? ReliabilityName(rk) : "reliability?");
  dds_durability_kind_t dk;
  add(dds_qget_durability(qos, &dk) ? DurabilityName(dk) : "durability?");
  dds_history_kind_t hk;
  int32_t depth;
  if (dds_qget_history(qos, &hk, &depth)) {
    add(hk == DDS_HISTORY_KEEP_ALL ? std::string("keep_all")
                                   : "keep_last(" + std::to_string(depth) + ")");
  } else {
    add("history?");
  }
  dds_liveliness_kind_t lk;
  dds_duration_t lease;
  if (dds_qget_liveliness(qos, &lk, &lease)) {
    add(std::string(LivelinessName(lk)) + "(" + DurationText(lease) + ")");
  } else {
    add("liveliness?");
  }
  dds_duration_t deadline;
  add("deadline(" +
      (dds_qget_deadline(qos, &deadline) ? DurationText(deadline) : std::string("?")) + ")");
  dds_ownership_kind_t ok;
  if (dds_qget_ownership(qos, &ok) && ok == DDS_OWNERSHIP_EXCLUSIVE) add("exclusive");
  const std::vector<std::string> parts = Partitions(qos);
  if (!parts.empty()) {
    std::string p = "partitions(";
    for (size_t i = 0; i < parts.size(); ++i) p += (i ? "," : "") + parts[i];
    add(p + ")");
  }
  return s;
}

long long NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void PrintLine(const std::string& line) {
  errno = 0;
  const bool ok = std::fwrite(line.data(), 1, line.size(), stdout) == line.size() &&
                  std::fputc('\n', stdout) != EOF && std::fflush(stdout) == 0;
  if (!ok) {
    if (errno == EPIPE) throw OutputClosed{};
    throw SpyError(kFailure, std::string("writing to stdout: ") + std::strerror(errno));
  }
}

}  // namespace formation::spy
