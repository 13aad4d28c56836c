// Defences against hostile or broken peers on the domain (README.md,
// "Hostile input"; docs/dds.md#who-wrote-a-sample):
//   - RejectionLog (rejection_log.hpp): every rejected sample counted by
//     topic and reason, with a rate-limited warning;
//   - WriterDirectory: which participant a received sample's writer belongs
//     to (sample_info.publication_handle -> participant key), so a node can
//     accept a robot's output only from the process that announced itself
//     as that robot (Barrier binds names to participant keys);
//   - SampleFilter: a Cyclone topic filter that drops invalid samples and
//     samples of writers already identified as impostors *before* they enter
//     the reader history. Without it a keyless KEEP_LAST reader (world_tick,
//     mission, obstacles) holds whatever arrived last: a flood of garbage
//     from an outsider would replace the real sample before the node takes it.
//     WriterFilter drops the denied writers' samples only (no deserialization),
//     for a reader whose listener takes and checks every sample as it arrives;
//
// Without DDS Security any process on the domain can write any topic; this
// limits what it can do (nothing it sends is used, memory stays bounded) but
// cannot stop it from announcing itself first under a name nobody has
// claimed yet ("first come binds"). Secure mode (docs/security.md) is the
// answer to that.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include "formation.h"
#include "formation/scenario.hpp"
#include "formation_dds/topic.hpp"
#include "formation_transport/rejection_log.hpp"

namespace formation::transport {

/// Maps the publication handle of a received sample (dds_sample_info_t::
/// publication_handle) to its writer's participant key, through
/// dds_get_matched_publication_data on the reader, with a cache (a handle
/// names one writer for the life of the process). Not thread-safe: use it
/// from the node's thread only (never from a filter or listener: the lookup
/// takes the reader's locks).
class WriterDirectory {
 public:
  /// The participant of writer `publication` matched with `reader`, or none
  /// if it is not (or no longer) matched.
  std::optional<ParticipantKey> Lookup(dds_entity_t reader, dds_instance_handle_t publication);
  /// Participant keys of every writer currently matched with `reader`.
  static std::set<ParticipantKey> MatchedParticipants(dds_entity_t reader);
  /// Participant keys of every reader currently matched with `writer`.
  static std::set<ParticipantKey> MatchedSubscribers(dds_entity_t writer);

 private:
  // Bounded: a flood of short-lived writers must not grow it without limit.
  static constexpr std::size_t kMaxCached = 4096;
  std::map<dds_instance_handle_t, ParticipantKey> cache_;
};

/// A receive-path filter for one topic entity (set it before creating the
/// reader on that topic; that topic must serve only this reader). Cyclone
/// calls Accept() on its receive thread for every sample before storing it:
/// a sample that fails `check` (returns a reason) or comes from a denied
/// writer is dropped and counted in `log` under `topic_name`, and never
/// takes a place in the history.
class SampleFilterBase {
 public:
  SampleFilterBase(std::string topic_name, RejectionLog& log)
      : topic_name_(std::move(topic_name)), log_(log) {}
  SampleFilterBase(const SampleFilterBase&) = delete;
  SampleFilterBase& operator=(const SampleFilterBase&) = delete;
  /// Virtual: an owner may hold either filter through this base (Inbound).
  virtual ~SampleFilterBase() = default;

  /// Drops every later sample of this writer (an identified impostor).
  /// Bounded to kMaxDenied writers; beyond that they are still rejected by
  /// the node after taking (it checks every sample), only not before.
  void Deny(dds_instance_handle_t publication);
  bool Denied(dds_instance_handle_t publication) const;
  /// Attaches the filter to `topic` (dds_set_topic_filter_extended).
  void Install(dds_entity_t topic);

 protected:
  /// What is wrong with `sample`, if anything. Called only when ChecksContent().
  virtual ContentVerdict CheckSample(const void* /*sample*/) const { return kValidContent; }
  /// False: the filter looks at the sample info only (WriterFilter), and
  /// Cyclone does not deserialize the sample for it.
  virtual bool ChecksContent() const { return true; }

 private:
  static bool Accept(const void* sample, const dds_sample_info_t* info, void* self);
  static bool AcceptWriter(const dds_sample_info_t* info, void* self);
  /// Whether a sample of `info`'s writer passes: not a denied writer (counted).
  bool WriterAllowed(const dds_sample_info_t* info);
  static constexpr std::size_t kMaxDenied = 1024;
  std::string topic_name_;
  RejectionLog& log_;
  mutable std::mutex mutex_;
  std::set<dds_instance_handle_t> denied_;
};

template <class T>
class SampleFilter final : public SampleFilterBase {
 public:
  using CheckFn = std::function<ContentVerdict(const T&)>;
  SampleFilter(std::string topic_name, RejectionLog& log, CheckFn check)
      : SampleFilterBase(std::move(topic_name), log), check_(std::move(check)) {}

 protected:
  ContentVerdict CheckSample(const void* sample) const override {
    return check_(*static_cast<const T*>(sample));
  }

 private:
  CheckFn check_;
};

/// A receive-path filter that drops the samples of denied writers only,
/// from the sample info alone: Cyclone hands it no sample, so it costs no
/// deserialization. For a topic whose reader checks every sample's content
/// after taking it, with a data-available listener that takes each sample as
/// it is delivered (a robot's world_tick reader, once stepping: a content
/// filter would deserialize every tick a second time). Invalid samples of a writer not denied yet
/// then reach the history (KEEP_LAST qos::kHostileDepth) and are counted when taken: a flood of
/// them cannot push a valid sample out, as each is taken on arrival
/// (docs/dds.md#who-wrote-a-sample).
class WriterFilter final : public SampleFilterBase {
 public:
  using SampleFilterBase::SampleFilterBase;

 protected:
  bool ChecksContent() const override { return false; }
};

/// `topic` with `filter` installed (before any reader is created on it).
template <class T>
dds::Topic<T> Filtered(dds::Topic<T> topic, SampleFilterBase& filter) {
  filter.Install(topic.Handle());
  return topic;
}

/// The receive-path check of robot outputs in a run of `scenario`:
/// CheckRobotOutput, and the robot id must be one of the scenario's. With
/// `finite` false a sample whose only fault is a non-finite value passes: a
/// reader whose listener takes each sample on arrival checks that when it
/// takes it, and accepts it from the robot's own writer (a diverged robot,
/// see docs/dds.md#who-wrote-a-sample).
std::function<ContentVerdict(const formation_msgs_RobotOutput&)> RobotOutputCheck(
    const Scenario& scenario, bool finite = true);

/// The receive-path check of world ticks in a run of `scenario`:
/// CheckWorldTick, then CheckRelayedStates against the scenario's robot ids.
/// `finite` false: NaN and infinities are not looked at (as RobotOutputCheck).
std::function<ContentVerdict(const formation_msgs_WorldTick&)> WorldTickCheck(
    const Scenario& scenario, bool finite = true);

}  // namespace formation::transport
