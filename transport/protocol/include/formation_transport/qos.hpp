// QoS: one profile per topic of the project (the owning wrapper over
// dds_qos_t is in qos_object.hpp).
//
// Every process must build the QoS of a topic with the same profile function
// and the same arguments, for writers and readers alike. DDS matches a writer
// and a reader only if the offered QoS is at least what is requested:
//   - reliability: RELIABLE reader needs a RELIABLE writer;
//   - durability: a TRANSIENT_LOCAL reader needs a TRANSIENT_LOCAL writer (a
//     VOLATILE reader of a TRANSIENT_LOCAL writer matches but gets no history);
//   - liveliness: writer lease <= reader lease;
//   - deadline: writer period <= reader period.
// A mismatch is silent except for the *_INCOMPATIBLE_QOS statuses (see
// Writer::IncompatibleQos / Reader::IncompatibleQos) and WaitForMatched timing
// out, so pass the same lease and deadline everywhere (take them from the
// scenario, not from per-node defaults).
//
// Lockstep argument for the history depths (used below). The world publishes
// tick k+1 only after it holds RobotOutput k of every active robot, and a
// robot publishes output k only after it has taken tick k. Hence:
//   - WorldTick: when tick k+1 reaches a robot, that robot has already taken
//     tick k (it had to, to answer it). At most one unconsumed tick exists per
//     participating reader, so KEEP_LAST 1 never overwrites a needed sample.
//   - RobotOutput, read by the world: output k+1 of robot j needs tick k+1,
//     which needs the world to have consumed output k of j. Depth 1 suffices.
//   - RobotOutput, read by another robot i (neighbour state): robot j may
//     publish output k+1 as soon as it has tick k+1, possibly before robot i
//     has taken j's output k (tick k+1 and output k travel different paths).
//     Output k+2 of j needs tick k+2, which needs i's output k+1, which needs
//     i to have consumed j's output k. So at most two outputs of j (k and k+1)
//     are unconsumed at i: depth 2 suffices.
// These are the depths the lockstep loop needs, not the ones the profiles
// use: the writers keep kPassiveReaderDepth (32) samples per instance and
// the readers kHostileDepth (8), both below. A reliable KEEP_LAST writer can
// only resend to a slow reader what it still holds, and a reader outside the
// loop (formation_spy record, the live view), which the world does not wait
// for, falls behind when its process is not scheduled for a few steps: with
// 32 it misses samples only when more than 32 steps behind. The readers'
// extra depth is for hostile writers (see the reader profiles). The readers
// in the loop still take each sample as it comes.
//
// Liveliness: AUTOMATIC means Cyclone asserts it from its own threads, so a
// busy main loop does not lose liveliness, but a crashed (kill -9) or stopped
// (SIGSTOP) process does after about one lease (measured: 300 ms lease ->
// detected after ~0.22 s; the default participant lease alone takes ~10 s).
// A lease that is too short gives spurious losses on an overloaded machine
// (2 cores, tens of processes): liveliness then comes back by itself, which
// readers see as alive_count going up again.
#pragma once

#include <chrono>
#include <cstdint>

#include "formation_dds/duration.hpp"
#include "formation_dds/qos_object.hpp"

namespace formation::transport {

namespace qos {

// Default writer lease for the lockstep topics: long enough not to trip on a
// loaded 2-core machine, short enough to detect a dead robot in about a second.
inline constexpr dds::Duration kDefaultLease = std::chrono::seconds(1);
// Default: no deadline (lockstep steps have no fixed real-time period).
inline constexpr dds::Duration kNoDeadline = dds::kInfinite;
// How long a reliable write may block on a full writer history. KEEP_LAST
// writers do not block on history, so this only bounds resource-limit stalls.
inline constexpr dds::Duration kMaxBlocking = std::chrono::milliseconds(100);

// "formation/world_tick" (WorldTick, no key).
//   RELIABLE: a lost tick would stall the lockstep.
//   VOLATILE: a tick is only meaningful at its step; late joiners wait for the
//     next one (and are admitted via the Ready barrier, not via history).
//   KEEP_LAST kPassiveReaderDepth (the loop needs 1: see the lockstep
//     argument above).
//   Liveliness AUTOMATIC, `lease`: robots notice a dead world within a lease.
//   Deadline `deadline` (default none): a real-time run may set it to a few
//     step periods to be told (REQUESTED_DEADLINE_MISSED) that the world is
//     stalled but alive; a lockstep run should not, it has no fixed period.
dds::Qos WorldTick(dds::Duration lease = kDefaultLease, dds::Duration deadline = kNoDeadline);

// "formation/robot_output" (RobotOutput, key robot_id: one instance per robot).
//   RELIABLE: the world waits for every robot's output of the step.
//   VOLATILE: only the current step matters.
//   KEEP_LAST kPassiveReaderDepth per instance (the loop needs 2: see the
//     lockstep argument above; 1 would do for the world alone).
//   Liveliness AUTOMATIC, `lease`: the world detects a crashed robot within
//     about one lease (its instance becomes NOT_ALIVE_DISPOSED, its writer
//     not alive; see Reader).
//   Deadline as for WorldTick (per instance, i.e. per robot).
dds::Qos RobotOutput(dds::Duration lease = kDefaultLease, dds::Duration deadline = kNoDeadline);

// "formation/obstacles" (ObstacleSet, no key).
//   RELIABLE + TRANSIENT_LOCAL: static scene data that a robot starting after
//     the world must still receive (served from the world's writer history).
//   KEEP_LAST 1 (history and durability service): only the current set matters.
//   Liveliness AUTOMATIC, `lease` (default infinite): the world offers the
//     run's lease, so a reader requesting it (the planner) sees the instance
//     go not alive within about a lease of a crashed world, with no per-step
//     traffic (robots and tools request infinite: compatible, offered <=
//     requested).
dds::Qos ObstacleSet(dds::Duration lease = dds::kInfinite);

// "formation/mission" (Mission, no key).
//   RELIABLE + TRANSIENT_LOCAL, KEEP_LAST 1: the planner publishes the current
//     mission; late joiners get the latest one. A mission replaced before a
//     late joiner started is not replayed: a late joiner must not need
//     missions whose valid_from_step it has missed.
dds::Qos Mission();

// "formation/ready" (Ready, key node: one instance per node).
//   RELIABLE + TRANSIENT_LOCAL, KEEP_LAST 1 per node: the start-up barrier.
//     At most kMaxReadyInstances names (resource limits: an outsider
//     announcing endless names cannot grow a reader without bound).
//     A coordinator that starts (or matches) after a node announced itself
//     still receives the announcement; a node that exits is disposed
//     (auto-dispose on writer deletion) and drops out of the barrier.
dds::Qos Ready();

// "formation/robot_failure" (RobotFailure, key robot_id).
//   RELIABLE + TRANSIENT_LOCAL, KEEP_LAST 1 per robot: written once, before
//     the robot exits; not disposed when its writer goes, so the world
//     still reads it after the robot's liveliness is lost.
dds::Qos RobotFailure();

// Reader profiles (README.md, "Hostile input"): the writer's profile plus a deeper history and
// resource limits. History depth and resource limits are not request/offer
// policies, so these readers match the same writers. Why deeper: without
// DDS Security any process can write these topics; every node drops invalid
// samples and samples of identified impostor writers before they are stored
// (SampleFilter), but a *new* impostor writer is identified only when the
// node takes its first sample. Until then its well-formed samples share the
// history with the real writer's: with KEEP_LAST 1 (keyless topics) one such
// sample would replace the real tick or mission and stall the run. kHostile
// Depth samples leave room for a burst of that many between two takes.
// Memory bound per reader: max_samples samples (see each profile), whatever
// is sent.
inline constexpr int32_t kHostileDepth = 8;
// Writer depth of the per-step topics (see the lockstep argument at the top).
inline constexpr int32_t kPassiveReaderDepth = 32;
// Instances (robot ids) a RobotOutput reader holds; the filters also drop
// ids that are not in the scenario, so only the team's ids get instances.
inline constexpr int32_t kMaxOutputInstances = 1024;
// Ready instances (node names) a reader holds: a few per process.
inline constexpr int32_t kMaxReadyInstances = 4096;

// WorldTick: KEEP_LAST kHostileDepth, one instance.
dds::Qos WorldTickReader(dds::Duration lease = kDefaultLease, dds::Duration deadline = kNoDeadline);
// RobotOutput: KEEP_LAST kHostileDepth per instance, at most
// kMaxOutputInstances instances (kHostileDepth * kMaxOutputInstances samples).
// Ignores the writers of its own participant (DDS_IGNORELOCAL_PARTICIPANT):
// a robot does not read its own outputs, and a write is never delivered
// synchronously into the writing robot's own listener (DataListener).
dds::Qos RobotOutputReader(dds::Duration lease = kDefaultLease,
                           dds::Duration deadline = kNoDeadline);
// ObstacleSet and Mission: KEEP_LAST kHostileDepth, one instance.
dds::Qos ObstacleSetReader(dds::Duration lease = dds::kInfinite);
dds::Qos MissionReader();

}  // namespace qos
}  // namespace formation::transport
