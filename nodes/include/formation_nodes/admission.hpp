// Who wrote a received sample, and whether a node takes it. Every node binds
// a name ("world", "planner", "robot_<id>") to the participant that announced
// it at start-up (transport's Barrier); a sample counts only if its writer
// belongs to that participant (topic_rules.hpp: who may write what). This is
// the decision, without DDS: the node looks up the writer's participant and
// the name's owner, and Admission counts what it refuses and denies an
// outsider's writer at the topic filter by itself.
// docs/dds.md#who-wrote-a-sample.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "formation_nodes/topic_rules.hpp"
#include "formation_transport/rejection_log.hpp"

namespace formation::nodes {

using transport::ContentVerdict;
using transport::ParticipantKey;

/// Who wrote a sample for a named node's instance.
enum class Source {
  kOwner,    ///< the participant bound to the name
  kOther,    ///< another participant: an outsider, or an impostor
  kUnbound,  ///< nobody has announced the name yet
  kGone,     ///< the writer is no longer matched: it cannot be looked up
};

/// The source from the writer's participant (none: not matched any more)
/// and the name's owner (none: not announced yet).
Source Classify(const std::optional<ParticipantKey>& writer,
                const std::optional<ParticipantKey>& owner);

/// Whether a sample whose content check gave `verdict` is refused at a
/// receiver of `rule`: a valid sample passes, and so does a non-finite value
/// from the name's owner where the rule takes it (a diverged robot's state,
/// taken as the simulator takes it; the world's recorder stops the run
/// naming the quantity). Anything else is refused. Decided by the verdict's
/// kind, never by its reason's text.
inline bool RefusesContent(const ContentVerdict& verdict, Source from, const TopicRule& rule) {
  return !verdict.ok() && !(verdict.kind == ContentVerdict::Kind::kNonFinite &&
                            from == Source::kOwner && rule.owner_non_finite);
}

/// Whether a sample from `from` is taken without counting anything: the
/// owner's, or an unchecked writer's the rules accept.
inline bool Takes(const AdmissionRules& rules, Source from) {
  return from == Source::kOwner ||
         (from == Source::kUnbound && rules.unbound == Verdict::kAccept) ||
         (from == Source::kGone && rules.gone == Verdict::kAccept);
}

/// Why an outsider's sample of `step` is refused, for a receiver that takes
/// steps in [lowest, highest] from the owner: a step from the past, from the
/// future, or (in the window) only its writer.
const char* OutsiderReason(long long step, long long lowest, long long highest);

/// A writer, as the receiver knows it (DDS: dds_sample_info_t::publication_handle).
using WriterHandle = std::uint64_t;

/// The admission of one topic at one receiver (a TopicRule), counting every
/// refusal in a RejectionLog (which logs, rate-limited) and denying a
/// refused writer where the rule says so through `deny` (the topic filter's
/// Deny). Use it from one thread (or under one lock); the log itself is
/// thread-safe.
class Admission {
 public:
  using DenyFn = std::function<void(WriterHandle)>;
  /// `log` must outlive the admission; `deny` (may be empty: nothing is
  /// denied) is called for every kRejectDeny when rule.deny.
  Admission(const TopicRule& rule, transport::RejectionLog& log, DenyFn deny = {})
      : rule_(rule), topic_(rule.topic), log_(log), deny_(std::move(deny)) {}

  const TopicRule& rule() const { return rule_; }
  const std::string& topic() const { return topic_; }

  /// The content check of a sample from `from`: true (counted under the
  /// verdict's reason) when RefusesContent.
  bool RefuseContent(const ContentVerdict& verdict, Source from, const std::string& detail = "");

  /// A data sample of step `step` (its content already checked) of writer
  /// `writer` from `from`, for a receiver that takes steps [lowest, highest]
  /// from the owner. The owner's: kAccept. Another participant's: counted by
  /// OutsiderReason, kRejectDeny (and the writer denied). A writer that
  /// cannot be checked: as the rules say (counted when refused).
  Verdict Data(Source from, WriterHandle writer, long long step, long long lowest,
               long long highest, const std::string& detail = "");

  /// A dispose or a lost writer (a sample without data) of a named
  /// instance. Another participant's (and an unbound writer's, when the rules
  /// treat it as another's): an impostor's dispose, counted, kRejectDeny (and
  /// the writer denied). Otherwise kOwnerGone if the instance is not alive
  /// any more, else kIgnore.
  Verdict Disposal(Source from, WriterHandle writer, bool instance_alive,
                   const std::string& detail = "");

  /// Counts a refusal for `reason` (unknown ids, impostors, ...).
  void Reject(const std::string& reason, const std::string& detail = "");

  /// Count of refusals for `reason` on this topic.
  long long Count(const std::string& reason) const { return log_.Get(topic_, reason); }

 private:
  Verdict Refuse(Verdict verdict, WriterHandle writer, long long step, long long lowest,
                 long long highest, const std::string& detail);
  Verdict Denied(Verdict verdict, WriterHandle writer);

  TopicRule rule_;
  std::string topic_;
  transport::RejectionLog& log_;
  DenyFn deny_;
};

}  // namespace formation::nodes
