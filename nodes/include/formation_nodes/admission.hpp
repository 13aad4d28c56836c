// Who wrote a received sample, and whether a node takes it. Every node binds
// a name ("world", "planner", "robot_<id>") to the participant that announced
// it at start-up (transport's Barrier); a sample counts only if its writer
// belongs to that participant. This is the decision, without DDS: the node
// looks up the writer's participant and the name's owner, and acts on the
// verdict (keep the sample, or deny the writer at its topic filter).
// docs/dds.md#who-wrote-a-sample.
#pragma once

#include <optional>
#include <string>

#include "formation_transport/rejection_log.hpp"

namespace formation::nodes {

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

/// Whether a sample whose content check gave `why` is refused: an empty
/// reason passes, and so does a non-finite value from the name's owner (a
/// diverged robot's state, taken as the simulator takes it; the world's
/// recorder stops the run naming the quantity). Anything else is refused.
inline bool RefusesContent(const std::string& why, Source from) {
  return !why.empty() && !(why == transport::kNonFiniteValue && from == Source::kOwner);
}

/// Why an outsider's sample of `step` is refused, for a receiver that takes
/// steps in [lowest, highest] from the owner: a step from the past, from the
/// future, or (in the window) only its writer.
const char* OutsiderReason(long long step, long long lowest, long long highest);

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

/// The admission rules of one topic, counting every refusal in a
/// RejectionLog (which logs, rate-limited). Use it from one thread (or under
/// one lock); the log itself is thread-safe.
class Admission {
 public:
  Admission(std::string topic, transport::RejectionLog& log, AdmissionRules rules = {})
      : topic_(std::move(topic)), log_(log), rules_(rules) {}

  const std::string& topic() const { return topic_; }

  /// A data sample of step `step` (its content already checked) from
  /// `from`, for a receiver that takes steps [lowest, highest] from the
  /// owner. The owner's: kAccept. Another participant's: counted by
  /// OutsiderReason, kRejectDeny (deny the writer at the topic filter).
  /// A writer that cannot be checked: as the rules say (counted when refused).
  Verdict Data(Source from, long long step, long long lowest, long long highest,
               const std::string& detail = "");

  /// A dispose or a lost writer (a sample without data) of a named
  /// instance. Another participant's (and an unbound writer's, when the rules
  /// treat it as another's): an impostor's dispose, counted, kRejectDeny.
  /// Otherwise kOwnerGone if the instance is not alive any more, else kIgnore.
  Verdict Disposal(Source from, bool instance_alive, const std::string& detail = "");

  /// Counts a refusal for `reason` (content checks, unknown ids, ...).
  void Reject(const std::string& reason, const std::string& detail = "");

  /// Count of refusals for `reason` on this topic.
  long long Count(const std::string& reason) const { return log_.Get(topic_, reason); }

 private:
  Verdict Refuse(Verdict verdict, Source from, long long step, long long lowest, long long highest,
                 const std::string& detail);

  std::string topic_;
  transport::RejectionLog& log_;
  AdmissionRules rules_;
};

}  // namespace formation::nodes
