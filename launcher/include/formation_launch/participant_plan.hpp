// Where each process of a multi-process run sits on the DDS domain: its
// host (network namespace), its Cyclone DDS participant index there, and the
// UDP ports that index binds. The one place the project computes Cyclone's
// port formula; every script and program that needs a port asks this file
// (C++) or `formation_launch port` / `formation_launch plan` (shell).
#pragma once

#include <string>
#include <vector>

namespace formation::launch {

/// Cyclone DDS's port plan (its defaults: PB 7400, DG 250, PG 2, D1 10).
inline constexpr int kBasePort = 7400;      ///< port of domain 0's discovery multicast
inline constexpr int kDomainGain = 250;     ///< ports per domain
inline constexpr int kParticipantGain = 2;  ///< ports per participant index
inline constexpr int kUnicastOffset = 10;   ///< first unicast discovery port after the base
/// The highest participant index whose ports stay inside its domain's
/// block (higher ones take the next domain's ports).
inline constexpr int kMaxParticipantIndex = 119;
/// Participant indices kept free beyond the run's own processes (a tool
/// such as formation_spy joining the domain).
inline constexpr int kSpareIndices = 8;

/// The unicast discovery port of participant `index` on `domain`:
/// 7400 + 250 domain + 10 + 2 index. Its data port is this plus one.
int DiscoveryPort(int domain, int index);

/// The highest domain whose ports for indices 0..max_index all lie below
/// `port_limit` (e.g. the first port of the kernel's ephemeral range);
/// -1 if none does.
int HighestDomainBelow(int port_limit, int max_index);

/// One process of a run and its place.
struct Placement {
  std::string name;  ///< "world", "planner", "robot_<id>", "view"
  int host = 0;      ///< index of its host (network namespace); 0 without --netns
  int index = 0;     ///< its participant index on that host
};

/// The participant plan of a run: world 0 and planner 1 on the first host,
/// the robots in equal blocks over the hosts (indices from 2 on each), the
/// live-view bridge after the robots of the first host.
struct ParticipantPlan {
  int per_host = 0;  ///< robots on each host at most
  int max_index =
      0;  ///< MaxAutoParticipantIndex of every process: the highest index a process may take
  std::vector<Placement> processes;  ///< world, planner, robot_<id> in the order of robot_ids, view
  /// Whether the fixed indices fit in a domain's ports (per_host + 2 <= 119).
  bool Fits() const;
  /// The place of process `name`; throws std::out_of_range if none.
  const Placement& Of(const std::string& name) const;
  /// The highest port the run's indices use on `domain` (a data port).
  int TopPort(int domain) const;
};

/// The plan of robots `robot_ids` over `n_hosts` hosts (>= 1).
ParticipantPlan MakeParticipantPlan(const std::vector<int>& robot_ids, int n_hosts);

}  // namespace formation::launch
