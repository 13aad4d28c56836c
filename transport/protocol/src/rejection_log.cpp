#include "formation_transport/rejection_log.hpp"

#include <spdlog/spdlog.h>

#include <cstdio>

namespace formation::transport {

std::string FormatKey(const ParticipantKey& key) {
  std::string out;
  char byte[3];
  for (std::uint8_t b : key) {
    std::snprintf(byte, sizeof byte, "%02x", b);
    out += byte;
  }
  return out;
}

// ---- RejectionLog -------------------------------------------------------------

void RejectionLog::Count(const std::string& topic, const std::string& reason,
                         const std::string& detail) {
  const auto now = std::chrono::steady_clock::now();
  long long count = 0, since = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Entry& e = entries_[{topic, reason}];
    ++e.count;
    const bool first = e.count == 1;
    if (!first && now - e.last_log < period_) return;
    since = e.count - e.logged;
    e.logged = e.count;
    e.last_log = now;
    count = e.count;
  }
  if (count == 1) {
    spdlog::warn(
        "{}: rejected a sample ({}){}{}; further ones are counted, logged at most once a second",
        topic, reason, detail.empty() ? "" : ": ", detail);
  } else {
    spdlog::warn("{}: rejected {} more samples ({}), {} in all", topic, since, reason, count);
  }
}

long long RejectionLog::Total() const {
  std::lock_guard<std::mutex> lock(mutex_);
  long long total = 0;
  for (const auto& [key, e] : entries_) total += e.count;
  return total;
}

long long RejectionLog::Get(const std::string& topic, const std::string& reason) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find({topic, reason});
  return it == entries_.end() ? 0 : it->second.count;
}

namespace {
// Reasons and topic names are our own constants, but escape anyway.
std::string Quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    out += c;
  }
  return out + "\"";
}
}  // namespace

std::string RejectionLog::Json() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string out = "{";
  std::string topic;
  for (const auto& [key, e] : entries_) {
    if (key.first != topic) {
      if (!topic.empty()) out += "}, ";
      topic = key.first;
      out += Quoted(topic) + ": {";
    } else {
      out += ", ";
    }
    out += Quoted(key.second) + ": " + std::to_string(e.count);
  }
  if (!topic.empty()) out += "}";
  return out + "}";
}

std::map<std::string, std::map<std::string, long long>> RejectionLog::Counts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::map<std::string, std::map<std::string, long long>> out;
  for (const auto& [key, e] : entries_) out[key.first][key.second] = e.count;
  return out;
}

std::string RejectionLog::Summary() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (entries_.empty()) return "none";
  std::string out, topic;
  for (const auto& [key, e] : entries_) {
    if (key.first != topic) {
      if (!topic.empty()) out += "; ";
      topic = key.first;
      out += topic + ": ";
    } else {
      out += ", ";
    }
    out += key.second + " " + std::to_string(e.count);
  }
  return out;
}

}  // namespace formation::transport
