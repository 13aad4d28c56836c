#include "formation_transport/barrier.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <iterator>
#include <stdexcept>
#include <utility>

#include "formation_dds/error.hpp"
#include "formation_transport/qos.hpp"
#include "formation_transport/topic_names.hpp"
#include "formation_transport/topics.hpp"

namespace formation::transport {
namespace {

constexpr dds_attach_t kDataTag = 1;
constexpr dds_attach_t kInterruptTag = 2;

// Fields of Ready are string<64>, i.e. char[65] in C.
constexpr std::size_t kMaxName = sizeof(formation_msgs_Ready{}.node) - 1;
static_assert(sizeof(formation_msgs_Ready{}.role) - 1 == kMaxName);

std::string Validated(std::string value, const char* field, bool allow_empty) {
  if ((!allow_empty && value.empty()) || value.size() > kMaxName ||
      value.find('\0') != std::string::npos) {
    throw std::invalid_argument(std::string("Barrier: ") + field + " must be " +
                                (allow_empty ? "" : "non-empty and ") + "at most " +
                                std::to_string(kMaxName) + " characters: '" + value + "'");
  }
  return value;
}

void CopyName(char (&dst)[kMaxName + 1], const std::string& src) {
  std::memset(dst, 0, sizeof dst);
  std::memcpy(dst, src.data(), std::min(src.size(), kMaxName));
}

std::string FromName(const char (&src)[kMaxName + 1]) {
  return std::string(src, strnlen(src, sizeof src));
}

}  // namespace

Barrier::Barrier(const dds::Participant& participant, std::string node, std::string role,
                 int32_t robot_id)
    : node_(Validated(std::move(node), "node", false)),
      role_(Validated(std::move(role), "role", true)),
      robot_id_(robot_id),
      topic_(MakeTopic<formation_msgs_Ready>(participant)),
      writer_(participant, topic_, qos::Ready()),
      reader_(participant, topic_, qos::Ready()),
      condition_(reader_, DDS_ANY_STATE),
      interrupt_(participant),
      waitset_(participant) {
  waitset_.Attach(condition_, kDataTag);
  waitset_.Attach(interrupt_, kInterruptTag);
  dds_guid_t guid;
  dds::Check(dds_get_guid(participant.Handle(), &guid), "dds_get_guid");
  std::memcpy(own_key_.data(), guid.v, own_key_.size());
}

void Barrier::Announce() {
  formation_msgs_Ready sample{};
  CopyName(sample.node, node_);
  CopyName(sample.role, role_);
  sample.robot_id = robot_id_;
  sample.pid = static_cast<int32_t>(getpid());
  writer_.Write(sample);
}

void Barrier::Withdraw() {
  formation_msgs_Ready key{};
  CopyName(key.node, node_);
  writer_.Dispose(key);
}

void Barrier::Poll() {
  reader_.Take([this](const formation_msgs_Ready& s, const dds_sample_info_t& info) {
    std::string node = FromName(s.node);
    // The writer's participant; none if that writer is already gone (a
    // dispose caused by its deletion or lease expiry).
    const std::optional<ParticipantKey> from =
        directory_.Lookup(reader_.Handle(), info.publication_handle);
    const auto owner = owners_.find(node);
    if (!dds::IsAlive(info)) {
      // A dispose of a name nobody announced yet binds it like an
      // announcement would (a replay can deliver the dispose alone: KEEP_LAST
      // 1 keeps the later of the two).
      if (from && owner == owners_.end()) owners_.emplace(node, *from);
      if (from && owner != owners_.end() && *from != owner->second) {
        candidates_[node].erase(*from);  // an outsider retracted its own claim
        return;
      }
      ready_.erase(node);  // disposed by its owner, or its writer is gone
      departed_.insert(node);
      return;
    }
    if (!info.valid_data) return;
    if (!from) return;  // writer unmatched since: cannot tell who it was
    ReadyInfo r;
    r.node = node;
    r.role = FromName(s.role);
    r.robot_id = s.robot_id;
    r.pid = s.pid;
    r.participant = *from;
    if (owner == owners_.end()) {
      owners_.emplace(node, *from);  // first come binds
    } else if (owner->second != *from) {
      if (log_)
        log_->Count(std::string(kReadyTopic), kImpostor,
                    "'" + node + "' announced by a second participant");
      if (rebindable_.count(node)) candidates_[node][*from] = r;
      return;
    }
    ready_[node] = std::move(r);
  });
  if (!candidates_.empty()) Rebind();
}

void Barrier::Rebind() {
  std::set<ParticipantKey> alive;
  bool looked = false;
  for (auto it = candidates_.begin(); it != candidates_.end();) {
    auto& [node, claims] = *it;
    if (!looked) {
      alive = WriterDirectory::MatchedParticipants(reader_.Handle());
      looked = true;
    }
    for (auto c = claims.begin(); c != claims.end();) {
      c = alive.count(c->first) ? std::next(c) : claims.erase(c);
    }
    const auto owner = owners_.find(node);
    if (owner != owners_.end() && !alive.count(owner->second) && !claims.empty()) {
      // The owner has left the domain: a claimant still here takes over
      // (the highest key: any choice would do, this one is deterministic).
      const ReadyInfo next = claims.rbegin()->second;
      owner->second = next.participant;
      ready_[node] = next;
      claims.erase(next.participant);
    }
    it = claims.empty() ? candidates_.erase(it) : std::next(it);
  }
}

std::optional<ParticipantKey> Barrier::Owner(const std::string& node) const {
  const auto it = owners_.find(node);
  if (it == owners_.end()) return std::nullopt;
  return it->second;
}

std::vector<std::string> Barrier::WaitForReady(const std::set<std::string>& expected,
                                               dds::Duration timeout) {
  const dds_time_t deadline = dds::DeadlineFromNow(timeout);
  auto missing = [&] {
    std::vector<std::string> out;
    for (const std::string& name : expected) {
      if (ready_.find(name) == ready_.end()) out.push_back(name);
    }
    return out;  // sorted: std::set iterates in order
  };
  for (;;) {
    Poll();
    std::vector<std::string> still_missing = missing();
    if (still_missing.empty() || interrupt_.Take()) return still_missing;
    std::array<dds_attach_t, 2> triggered{};
    if (waitset_.WaitUntil(triggered, deadline) == 0) {
      Poll();
      return missing();
    }
  }
}

void Barrier::Interrupt() {
  interrupt_.Set(true);
}

std::string Barrier::RobotNodeName(int32_t robot_id) {
  return transport::RobotNodeName(robot_id);
}

std::vector<std::string> Barrier::NotPresent(const std::vector<std::string>& names) const {
  std::vector<std::string> out;
  for (const std::string& name : names) {
    if (Present(name)) continue;
    const bool left = Departed(name) || Departed(name + "/present");
    out.push_back(name + (left ? " (left)" : " (not on the domain)"));
  }
  return out;
}

std::string Barrier::FormatMissing(const std::vector<std::string>& missing) {
  if (missing.empty()) return {};
  std::string out = "missing: ";
  for (std::size_t i = 0; i < missing.size(); ++i) {
    if (i > 0) out += ", ";
    out += missing[i];
  }
  return out;
}

}  // namespace formation::transport
