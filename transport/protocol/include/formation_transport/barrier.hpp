// Start-up barrier over the keyed TRANSIENT_LOCAL "formation/ready" topic
// (why: docs/dds.md#matching-is-asymmetric-the-start-up-barrier).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "formation.h"
#include "formation_dds/duration.hpp"
#include "formation_dds/participant.hpp"
#include "formation_dds/reader.hpp"
#include "formation_dds/topic.hpp"
#include "formation_dds/waitset.hpp"
#include "formation_dds/writer.hpp"
#include "formation_transport/hostile.hpp"

namespace formation::transport {

// One announcement seen on the ready topic.
struct ReadyInfo {
  std::string node;
  std::string role;
  int32_t robot_id = -1;
  int32_t pid = 0;
  ParticipantKey participant{};  ///< the announcing process's DDS participant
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
//
// Binding (docs/dds.md#who-wrote-a-sample): a name belongs to the participant that announced (or
// disposed) it first. A later announcement of the same name from another participant is
// an impostor: counted (RejectionLog, topic formation/ready, "impostor") and
// ignored, and so is a dispose of the name by anyone but its owner. Except
// for names passed to AllowRebind() (the planner, which may be restarted as
// a new process): once the bound participant has no writer left on the
// ready topic (it exited, or its lease expired after a crash), the most
// recent other announcer still on the domain takes the name over.
// Owner(name) gives the bound participant, for checking who wrote a sample.
class Barrier {
 public:
  // node: this process's unique name (at most 64 characters), e.g. "world",
  // "planner", RobotNodeName(3). role: "world", "planner", "robot", "tool".
  Barrier(const dds::Participant& participant, std::string node, std::string role,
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
  std::vector<std::string> WaitForReady(const std::set<std::string>& expected,
                                        dds::Duration timeout);
  // Wakes a WaitForReady blocked in another thread (e.g. on SIGINT handling).
  void Interrupt();

  // The live announcements received so far (after the last WaitForReady or Poll).
  const std::map<std::string, ReadyInfo>& Ready() const noexcept { return ready_; }
  // Takes pending announcements without waiting.
  void Poll();
  /// Whether `node`'s announcement has been withdrawn or its writer has gone
  /// since this process started (not by another participant than its
  /// owner). Seen even when the announcement itself was never read: a run
  /// short enough to come and go between two polls leaves only the
  /// withdrawal in the reader (keep last 1 per node).
  bool Departed(const std::string& node) const { return departed_.count(node) > 0; }

  const std::string& Node() const noexcept { return node_; }

  /// The participant bound to `node` (see Binding above), if any.
  std::optional<ParticipantKey> Owner(const std::string& node) const;
  /// This process's own participant key.
  const ParticipantKey& OwnKey() const noexcept { return own_key_; }
  /// Lets a new participant take `node` over once its owner is gone.
  void AllowRebind(const std::string& node) { rebindable_.insert(node); }
  /// Where impostor announcements are counted (may be null: not counted).
  void SetRejectionLog(RejectionLog* log) { log_ = log; }
  /// The ready reader (e.g. to look up writers with a WriterDirectory).
  dds_entity_t ReaderHandle() const noexcept { return reader_.Handle(); }

  /// Which of `names` are not on the domain as seen from here (after the
  /// last Poll), each with why: "robot_2 (not on the domain)" when neither
  /// "robot_2" nor "robot_2/present" was ever announced, "robot_2 (left)"
  /// when its announcement was withdrawn or its writer is gone. A name
  /// announced live under either form is left out. Start-up messages say
  /// with it whom a node waits for (docs/dds.md, "Start-up messages").
  std::vector<std::string> NotPresent(const std::vector<std::string>& names) const;
  /// Whether `node` or `node + "/present"` has a live announcement.
  bool Present(const std::string& node) const {
    return ready_.count(node) > 0 || ready_.count(node + "/present") > 0;
  }

  // "robot_<id>".
  static std::string RobotNodeName(int32_t robot_id);
  // "missing: robot_3, robot_4" (empty string if none).
  static std::string FormatMissing(const std::vector<std::string>& missing);

 private:
  std::string node_;
  std::string role_;
  int32_t robot_id_;
  dds::Topic<formation_msgs_Ready> topic_;
  dds::Writer<formation_msgs_Ready> writer_;
  dds::Reader<formation_msgs_Ready> reader_;
  dds::ReadCondition condition_;
  dds::GuardCondition interrupt_;
  dds::WaitSet waitset_;
  std::map<std::string, ReadyInfo> ready_;
  std::set<std::string> departed_;  ///< names whose announcement was withdrawn (Departed)
  // Bindings outlive a dispose: a name, once bound, stays with its
  // participant (a restarted robot is a new participant and is refused).
  std::map<std::string, ParticipantKey> owners_;
  // Other participants' latest announcements of a rebindable name.
  std::map<std::string, std::map<ParticipantKey, ReadyInfo>> candidates_;
  std::set<std::string> rebindable_;
  WriterDirectory directory_;
  ParticipantKey own_key_{};
  RejectionLog* log_ = nullptr;
  void Rebind();
};

}  // namespace formation::transport
