#include "formation_launch/participant_plan.hpp"

#include <algorithm>
#include <stdexcept>

namespace formation::launch {

int DiscoveryPort(int domain, int index) {
  return kBasePort + kDomainGain * domain + kUnicastOffset + kParticipantGain * index;
}

int HighestDomainBelow(int port_limit, int max_index) {
  // DiscoveryPort(d, max_index) + 1 < port_limit, the largest such d.
  const int room = port_limit - 1 - (DiscoveryPort(0, max_index) + 1);
  return room < 0 ? -1 : room / kDomainGain;
}

bool ParticipantPlan::Fits() const {
  return per_host + 2 <= kMaxParticipantIndex;
}

const Placement& ParticipantPlan::Of(const std::string& name) const {
  for (const Placement& p : processes) {
    if (p.name == name) return p;
  }
  throw std::out_of_range("no process " + name + " in the participant plan");
}

int ParticipantPlan::TopPort(int domain) const {
  return DiscoveryPort(domain, max_index) + 1;
}

ParticipantPlan MakeParticipantPlan(const std::vector<int>& robot_ids, int n_hosts) {
  if (n_hosts < 1) throw std::invalid_argument("MakeParticipantPlan: at least one host");
  ParticipantPlan plan;
  const int n = static_cast<int>(robot_ids.size());
  plan.per_host = (n + n_hosts - 1) / n_hosts;
  plan.max_index = std::min(plan.per_host + 2 + kSpareIndices, kMaxParticipantIndex);
  plan.processes.push_back({"world", 0, 0});
  plan.processes.push_back({"planner", 0, 1});
  for (int p = 0; p < n; ++p) {
    const int host = plan.per_host > 0 ? p / plan.per_host : 0;
    const int index = 2 + (plan.per_host > 0 ? p % plan.per_host : 0);
    plan.processes.push_back({"robot_" + std::to_string(robot_ids[p]), host, index});
  }
  plan.processes.push_back({"view", 0, 2 + plan.per_host});
  return plan;
}

}  // namespace formation::launch
