// The project's five topics as seen by the spy: names, type names, and
// type-erased readers ("taps", samples out as JSON) and writers (samples in
// as JSON) built on formation_transport.
#pragma once

#include <dds/dds.h>

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "common.hpp"
#include "formation_dds/participant.hpp"

namespace formation::spy {

struct TopicSpec {
  std::string_view name;       ///< "formation/world_tick", ...
  std::string_view type_name;  ///< as on the wire: "formation_msgs::WorldTick", ...
  bool keyed;                  ///< one instance per key (robot_output: robot_id, ready: node)
  bool has_robot_id;           ///< samples carry robot ids (--robot filters on them)
  bool transient_local;        ///< late joiners get the writers' history
};

/// world_tick, robot_output, obstacles, mission, ready (in that order).
const std::vector<TopicSpec>& ProjectTopics();
/// nullptr if `name` is not one of them.
const TopicSpec* FindProjectTopic(std::string_view name);
/// "formation/world_tick, formation/robot_output, ..." for messages.
std::string ProjectTopicNames();
/// The recording file of a topic: '/' replaced by '_', plus ".jsonl".
std::string RecordingFileName(std::string_view topic);

/// A reader of one project topic. Its QoS is the topic's profile (qos.hpp)
/// except: history KEEP_ALL (the spy never overwrites samples it has not
/// taken yet), liveliness lease infinite as *requested* lease (so it matches
/// writers of any lease: a reader's requested lease must be >= the writer's;
/// the writers' own leases are still monitored), and, with best_effort, a
/// BEST_EFFORT reader for the volatile topics (no acknowledgements: it can
/// never hold a writer back; it may miss samples).
class Tap {
 public:
  virtual ~Tap() = default;
  virtual const TopicSpec& spec() const = 0;
  virtual dds_entity_t reader() const = 0;
  /// Takes every pending sample: on_sample(json, valid_data, info). For a
  /// state change (valid_data false) the JSON holds the key fields only.
  using SampleFn = std::function<void(const Json&, bool, const dds_sample_info_t&)>;
  virtual std::size_t Take(const SampleFn& on_sample) = 0;
  virtual uint32_t MatchedWriters() const = 0;
};

std::unique_ptr<Tap> MakeTap(const dds::Participant& participant, const TopicSpec& spec,
                             bool best_effort);

/// A writer of one project topic with the topic's profile and `lease`
/// (the run's lease: a reader of the run accepts a writer only if the
/// writer's lease is <= its own), except that world_tick and robot_output are
/// KEEP_ALL with a 10 s max_blocking_time: a fast replay is then paced by its
/// slowest reliable reader instead of dropping samples (history and blocking
/// time do not take part in matching).
class Publisher {
 public:
  virtual ~Publisher() = default;
  virtual const TopicSpec& spec() const = 0;
  /// Decodes (codec.hpp) and writes; throws std::runtime_error on bad JSON.
  virtual void Write(const Json& sample) = 0;
  /// Disposes the instance with these key fields (keyed topics; for the
  /// unkeyed ones the single instance).
  virtual void Dispose(const Json& key) = 0;
  /// Matched readers of other participants than this writer's own.
  virtual uint32_t MatchedRemoteReaders() const = 0;
  virtual bool WaitForAcks(dds::Duration timeout) const = 0;
};

std::unique_ptr<Publisher> MakePublisher(const dds::Participant& participant, const TopicSpec& spec,
                                         dds::Duration lease);

}  // namespace formation::spy
