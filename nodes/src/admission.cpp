#include "formation_nodes/admission.hpp"

namespace formation::nodes {

Source Classify(const std::optional<ParticipantKey>& writer,
                const std::optional<ParticipantKey>& owner) {
  if (!writer) return Source::kGone;
  if (!owner) return Source::kUnbound;
  return *owner == *writer ? Source::kOwner : Source::kOther;
}

const char* OutsiderReason(long long step, long long lowest, long long highest) {
  if (step < lowest) return transport::kStepFromPast;
  if (step > highest) return transport::kStepFromFuture;
  return transport::kImpostor;
}

Verdict Admission::Refuse(Verdict verdict, Source, long long step, long long lowest,
                          long long highest, const std::string& detail) {
  if (verdict == Verdict::kReject || verdict == Verdict::kRejectDeny) {
    Reject(OutsiderReason(step, lowest, highest), detail);
  }
  return verdict;
}

Verdict Admission::Data(Source from, long long step, long long lowest, long long highest,
                        const std::string& detail) {
  switch (from) {
    case Source::kOwner:
      return Verdict::kAccept;
    case Source::kOther:
      return Refuse(Verdict::kRejectDeny, from, step, lowest, highest, detail);
    case Source::kUnbound:
      return Refuse(rules_.unbound, from, step, lowest, highest, detail);
    case Source::kGone:
      return Refuse(rules_.gone, from, step, lowest, highest, detail);
  }
  return Verdict::kReject;
}

Verdict Admission::Disposal(Source from, bool instance_alive, const std::string& detail) {
  if (from == Source::kOther ||
      (from == Source::kUnbound && rules_.unbound == Verdict::kRejectDeny)) {
    Reject(transport::kImpostor, detail);
    return Verdict::kRejectDeny;
  }
  return instance_alive ? Verdict::kIgnore : Verdict::kOwnerGone;
}

void Admission::Reject(const std::string& reason, const std::string& detail) {
  log_.Count(topic_, reason, detail);
}

}  // namespace formation::nodes
