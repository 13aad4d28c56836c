// Start-up barrier over the keyed TRANSIENT_LOCAL "formation/ready" topic.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "formation.h"
#include "formation_transport/duration.hpp"
#include "formation_transport/participant.hpp"
#include "formation_transport/reader.hpp"
#include "formation_transport/topic.hpp"
#include "formation_transport/waitset.hpp"
#include "formation_transport/writer.hpp"

namespace formation::transport {

// One announcement seen on the ready topic.
struct ReadyInfo {
  std::string node;
  std::string role;
  int32_t robot_id = -1;
  int32_t pid = 0;
};

// Why a barrier: DDS matching is asymmetric, so the world seeing N matched
// readers does not mean each robot has matched the world's writer, and a
// volatile sample written right after matching can be lost. Protocol:
//   1. every process creates its writers/readers and a Barrier (early, so
//      discovery of the ready topic runs in parallel);
//   2. it waits for its own matches (Writer/Reader::WaitForMatched);
//   3. it calls Announce(): a keyed, TRANSIENT_LOCAL Ready sample, so even a
//      coordinator that starts later receives it;
//   4. the coordinator (world) calls WaitForReady(all expected node names)
//      and starts stepping only when it holds all of them.
// A node that exits (participant or Barrier deleted) or calls Withdraw() is
// disposed and drops out of Ready() at once; one that crashes drops out only
// when its participant lease expires (Cyclone default 10 s), since the ready
// topic has no writer lease of its own. The barrier is for start-up; watch the
// RobotOutput liveliness for failures while running.
class Barrier {
 public:
  // node: this process's unique name (at most 64 characters), e.g. "world",
  // "planner", RobotNodeName(3). role: "world", "planner", "robot", "tool".
  Barrier(const Participant& participant, std::string node, std::string role,
          int32_t robot_id = -1);

  // Publishes this node's Ready sample (with getpid()). Call after the
  // node's own writers and readers are matched.
  void Announce();
  // Disposes this node's Ready sample (it leaves the barrier).
  void Withdraw();

  // Blocks until every name in `expected` has announced itself (and is still
  // alive) or the timeout expires. Returns the names still missing, sorted;
  // empty means all are ready. Returns early (with the missing names) after
  // Interrupt().
  std::vector<std::string> WaitForReady(const std::set<std::string>& expected, Duration timeout);
  // Wakes a WaitForReady blocked in another thread (e.g. on SIGINT handling).
  void Interrupt();

  // The live announcements received so far (after the last WaitForReady or Poll).
  const std::map<std::string, ReadyInfo>& Ready() const noexcept { return ready_; }
  // Takes pending announcements without waiting.
  void Poll();

  const std::string& Node() const noexcept { return node_; }

  // "robot_<id>".
  static std::string RobotNodeName(int32_t robot_id);
  // "missing: robot_3, robot_4" (empty string if none).
  static std::string FormatMissing(const std::vector<std::string>& missing);

 private:
  std::string node_;
  std::string role_;
  int32_t robot_id_;
  Topic<formation_msgs_Ready> topic_;
  Writer<formation_msgs_Ready> writer_;
  Reader<formation_msgs_Ready> reader_;
  ReadCondition condition_;
  GuardCondition interrupt_;
  WaitSet waitset_;
  std::map<std::string, ReadyInfo> ready_;
};

}  // namespace formation::transport
