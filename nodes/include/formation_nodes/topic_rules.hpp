// Who may write each topic a node reads, in one table. A sample counts only
// if its writer belongs to the participant bound to the owner's name
// ("world", "planner", "robot_<id>"; transport's Barrier binds a name to the
// participant that announced it first, and formation/ready itself is ruled
// by the Barrier: first come binds, a rebindable name (the planner) passes
// to a new participant once its owner has gone). Everything that decides
// about a received sample consults this table:
//   - Admission (admission.hpp): its topic, its rules for a writer it
//     cannot check, whether it denies an outsider at the topic filter;
//   - RefusesContent: whether the owner's non-finite values are taken;
//   - the topic filters (transport's SampleFilter/WriterFilter, hostile.hpp)
//     and the content checks (convert.hpp's Check*) by `check`;
//   - the counts (RejectionLog) under `topic`.
// docs/dds.md#who-wrote-a-sample says why each rule is what it is.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "formation_transport/topic_names.hpp"

namespace formation::nodes {

/// What a node does with a sample after Admission has looked at it.
enum class Verdict {
  kAccept,      ///< use it
  kIgnore,      ///< drop it quietly (nothing wrong with it: e.g. a writer gone)
  kReject,      ///< counted; drop it
  kRejectDeny,  ///< counted; drop it and every later sample of its writer
  kOwnerGone,   ///< the owner's instance is no longer alive (its writer left or died)
};

/// What a receiver does with the data of a writer it cannot check: kAccept
/// (use it), kIgnore (drop it uncounted), kReject (count, drop) or
/// kRejectDeny (as another participant's).
struct AdmissionRules {
  Verdict unbound = Verdict::kRejectDeny;  ///< a writer for a name nobody has announced yet
  Verdict gone = Verdict::kReject;         ///< a writer no longer matched
};

/// Whose participant may write a topic.
enum class Owner {
  kWorld,    ///< "world"
  kPlanner,  ///< "planner"
  kRobot,    ///< "robot_<id>", the id the sample carries
  kBridge,   ///< "bridge", the live view's (formation_spy serve)
};

/// Where a sample's content is checked before it is stored.
enum class FilterCheck {
  kContent,      ///< SampleFilter: the content check and the denied writers
  kWritersOnly,  ///< WriterFilter: denied writers only; the content is checked when taken
};

/// One topic as one receiver reads it.
struct TopicRule {
  std::string_view topic;         ///< transport::k*Topic
  Owner owner;                    ///< whose samples count
  AdmissionRules rules;           ///< a writer that cannot be checked
  bool deny = true;               ///< an outsider's writer is denied at the topic filter
  bool owner_non_finite = false;  ///< the owner's non-finite values are taken (a diverged robot)
  FilterCheck check = FilterCheck::kContent;
};

namespace topic_rules {
using transport::kMissionTopic;
using transport::kObstaclesTopic;
using transport::kRobotFailureTopic;
using transport::kRobotOutputTopic;
using transport::kRunControlTopic;
using transport::kWorldTickTopic;

/// The world's ticks, at a robot. A tick it cannot check is dropped
/// uncounted. Non-finite values only in the world's own tick (a diverged
/// robot's relayed state or pose, as the simulator passes it on). Checked
/// when taken (each tick is taken on arrival: no second deserialization).
inline constexpr TopicRule kWorldTickAtRobot{
    .topic = kWorldTickTopic,
    .owner = Owner::kWorld,
    .rules = {.unbound = Verdict::kIgnore, .gone = Verdict::kIgnore},
    .owner_non_finite = true,
    .check = FilterCheck::kWritersOnly};
/// A robot's outputs, at the world: an unbound name's writer is an
/// outsider's; a writer gone is refused (counted) and cannot write again.
/// A robot's own non-finite output is a diverged robot, recorded as the
/// simulator records it (the recorder stops the run naming the quantity).
inline constexpr TopicRule kRobotOutputAtWorld{
    .topic = kRobotOutputTopic, .owner = Owner::kRobot, .rules = {}, .owner_non_finite = true};
/// A peer's outputs, at a robot: a writer that cannot be checked any more
/// (it left since) is taken, the robot keeps what it has.
inline constexpr TopicRule kRobotOutputAtPeer{
    .topic = kRobotOutputTopic,
    .owner = Owner::kRobot,
    .rules = {.unbound = Verdict::kAccept, .gone = Verdict::kAccept},
    .owner_non_finite = true};
/// The obstacles, at a robot: the world's only.
inline constexpr TopicRule kObstaclesAtRobot{
    .topic = kObstaclesTopic,
    .owner = Owner::kWorld,
    .rules = {.unbound = Verdict::kIgnore, .gone = Verdict::kIgnore}};
/// The obstacles, at the planner: only their presence is used (the world
/// is up, or gone), so a writer that cannot be checked is not refused; the
/// planner has no topic filter (nothing denied).
inline constexpr TopicRule kObstaclesAtPlanner{
    .topic = kObstaclesTopic,
    .owner = Owner::kWorld,
    .rules = {.unbound = Verdict::kIgnore, .gone = Verdict::kIgnore},
    .deny = false};
/// The mission, at a robot: the planner's only; an outsider's writer is not
/// denied at the filter: a restarted planner writes from a new participant
/// that owns the name only once the old one has left.
inline constexpr TopicRule kMissionAtRobot{
    .topic = kMissionTopic,
    .owner = Owner::kPlanner,
    .rules = {.unbound = Verdict::kIgnore, .gone = Verdict::kIgnore},
    .deny = false};
/// A robot's failure, at the world: from the robot's own participant, or a
/// writer already gone (the robot exits right after writing it). Anyone
/// else's is ignored with a warning, not counted (nodes::Takes).
inline constexpr TopicRule kRobotFailureAtWorld{
    .topic = kRobotFailureTopic,
    .owner = Owner::kRobot,
    .rules = {.unbound = Verdict::kIgnore, .gone = Verdict::kAccept},
    .deny = false};
/// The run control (pause, step, pace), at the world: the bridge's only; a
/// writer that cannot be checked is refused (counted); no topic filter (the
/// world reads at most a few samples a second of it).
inline constexpr TopicRule kRunControlAtWorld{
    .topic = kRunControlTopic,
    .owner = Owner::kBridge,
    .rules = {.unbound = Verdict::kReject, .gone = Verdict::kReject},
    .deny = false};
}  // namespace topic_rules

/// The name whose owner may write a sample of `rule`'s topic ("world",
/// "planner", or "robot_<robot_id>").
std::string OwnerName(const TopicRule& rule, int robot_id = -1);

}  // namespace formation::nodes
