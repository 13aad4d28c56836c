#include "formation_transport/barrier.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "formation_transport/qos.hpp"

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

Barrier::Barrier(const Participant& participant, std::string node, std::string role,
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
    if (!IsAlive(info)) {
      ready_.erase(node);  // disposed, or its writer is gone
    } else if (info.valid_data) {
      ReadyInfo& r = ready_[node];
      r.node = std::move(node);
      r.role = FromName(s.role);
      r.robot_id = s.robot_id;
      r.pid = s.pid;
    }
  });
}

std::vector<std::string> Barrier::WaitForReady(const std::set<std::string>& expected,
                                               Duration timeout) {
  const dds_time_t deadline = DeadlineFromNow(timeout);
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
  return "robot_" + std::to_string(robot_id);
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
