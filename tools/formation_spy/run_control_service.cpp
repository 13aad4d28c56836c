#include "run_control_service.hpp"

#include <arpa/inet.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "formation_transport/qos.hpp"
#include "formation_transport/run_control_topic.hpp"

namespace formation::spy {
namespace {
namespace tp = formation::transport;
namespace dds = formation::dds;
using Json = nlohmann::ordered_json;
constexpr const char* kPaused = "run.paused";
constexpr const char* kStep = "run.step";
constexpr const char* kPace = "run.pace";
constexpr double kMaxPace = 1e6;            ///< run.pace at most [sim s / wall s]
constexpr long long kMaxStepSet = 1000000;  ///< run.step at most per set
}  // namespace

bool ControlAllowed(const std::string& address, bool allow_remote) {
  if (allow_remote) return true;
  unsigned char b[16] = {};
  if (inet_pton(AF_INET, address.c_str(), b) == 1) return b[0] == 127;
  if (inet_pton(AF_INET6, address.c_str(), b) != 1) return false;
  static const unsigned char kLoopback6[16] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1};
  if (std::memcmp(b, kLoopback6, 16) == 0) return true;
  static const unsigned char kMapped[12] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff};
  return std::memcmp(b, kMapped, 12) == 0 && b[12] == 127;
}

std::string ApplyRunParameters(const std::string& body, RunControlState& state) {
  const Json j = Json::parse(body, nullptr, false);
  if (!j.is_array()) return "setParameters: 'parameters' must be an array";
  RunControlState next = state;
  for (const Json& p : j) {
    if (!p.is_object() || !p.contains("name") || !p["name"].is_string()) {
      return "setParameters: each parameter needs a string 'name'";
    }
    const std::string name = p["name"].get<std::string>();
    const Json value = p.value("value", Json());
    if (name == kPaused) {
      if (!value.is_boolean()) return std::string(kPaused) + ": must be true or false";
      next.paused = value.get<bool>();
    } else if (name == kStep) {
      if (!value.is_number_integer() || value.get<long long>() < 1 ||
          value.get<long long>() > kMaxStepSet) {
        return std::string(kStep) + ": must be an integer from 1 to " +
               std::to_string(kMaxStepSet) + " (samples to release)";
      }
      next.steps += value.get<long long>();
    } else if (name == kPace) {
      if (!value.is_number() || !std::isfinite(value.get<double>()) || value.get<double>() < 0 ||
          value.get<double>() > kMaxPace) {
        return std::string(kPace) + ": must be a number from 0 (unpaced) to 1e6";
      }
      next.pace = value.get<double>();
    } else {
      return "setParameters: unknown parameter '" + name.substr(0, 64) + "' (this server has " +
             kPaused + ", " + kStep + ", " + kPace + ")";
    }
  }
  state = next;
  return "";
}

bool ParameterWanted(const std::string& names, const std::string& name) {
  const Json wanted = Json::parse(names.empty() ? "[]" : names, nullptr, false);
  if (!wanted.is_array() || wanted.empty()) return true;
  for (const Json& w : wanted) {
    if (w.is_string() && w.get<std::string>() == name) return true;
  }
  return false;
}

std::string RunParameterValues(const RunControlState& state, const std::string& names) {
  auto want = [&](const char* n) { return ParameterWanted(names, n); };
  Json out = Json::array();
  if (want(kPaused)) out.push_back({{"name", kPaused}, {"value", state.paused}});
  if (want(kStep)) out.push_back({{"name", kStep}, {"value", state.steps}});
  if (want(kPace)) out.push_back({{"name", kPace}, {"value", state.pace}, {"type", "float64"}});
  return out.dump();
}

RunControlService::RunControlService(const dds::Participant& participant, bool allow_remote)
    : allow_remote_(allow_remote),
      barrier_(participant, std::string(tp::kBridgeNode), "tool"),
      topic_(tp::MakeTopic<formation_msgs_RunControl>(participant)),
      writer_(participant, topic_, tp::qos::RunControl()) {
  barrier_.Announce();
}

RunControlService::~RunControlService() = default;

foxglove::ParameterReply RunControlService::Handle(const foxglove::ParameterRequest& request) {
  std::lock_guard lock(mutex_);
  if (!request.set) return {RunParameterValues(state_, request.body), ""};
  if (!ControlAllowed(request.client_address, allow_remote_)) {
    return {"", "run control refused: client " + request.client_address +
                    " is not on loopback (start formation_spy serve with "
                    "--allow-remote-control to accept it)"};
  }
  RunControlState next = state_;
  if (std::string why = ApplyRunParameters(request.body, next); !why.empty()) return {"", why};
  state_ = next;
  Write();
  return {RunParameterValues(state_, ""), ""};
}

void RunControlService::Refresh() {
  std::lock_guard lock(mutex_);
  if (written_ && std::chrono::steady_clock::now() - last_write_ > std::chrono::seconds(1)) {
    Write();
  }
}

RunControlState RunControlService::state() const {
  std::lock_guard lock(mutex_);
  return state_;
}

void RunControlService::Write() {
  formation_msgs_RunControl c{};
  c.paused = state_.paused;
  c.steps = state_.steps;
  c.pace = state_.pace;
  writer_.Write(c);
  written_ = true;
  last_write_ = std::chrono::steady_clock::now();
}

}  // namespace formation::spy
