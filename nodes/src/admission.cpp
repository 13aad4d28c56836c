#include "formation_nodes/admission.hpp"

#include "formation_transport/topic_names.hpp"

namespace formation::nodes {

std::string OwnerName(const TopicRule& rule, int robot_id) {
  switch (rule.owner) {
    case Owner::kWorld:
      return std::string(transport::kWorldNode);
    case Owner::kPlanner:
      return std::string(transport::kPlannerNode);
    case Owner::kRobot:
      return transport::RobotNodeName(robot_id);
    case Owner::kBridge:
      return std::string(transport::kBridgeNode);
  }
  return "";
}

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

bool Admission::RefuseContent(const ContentVerdict& verdict, Source from,
                              const std::string& detail) {
  if (!RefusesContent(verdict, from, rule_)) return false;
  Reject(verdict.reason, detail);
  return true;
}

Verdict Admission::Denied(Verdict verdict, WriterHandle writer) {
  if (verdict == Verdict::kRejectDeny && rule_.deny && deny_) deny_(writer);
  return verdict;
}

Verdict Admission::Refuse(Verdict verdict, WriterHandle writer, long long step, long long lowest,
                          long long highest, const std::string& detail) {
  if (verdict == Verdict::kReject || verdict == Verdict::kRejectDeny) {
    Reject(OutsiderReason(step, lowest, highest), detail);
  }
  return Denied(verdict, writer);
}

Verdict Admission::Data(Source from, WriterHandle writer, long long step, long long lowest,
                        long long highest, const std::string& detail) {
  switch (from) {
    case Source::kOwner:
      return Verdict::kAccept;
    case Source::kOther:
      return Refuse(Verdict::kRejectDeny, writer, step, lowest, highest, detail);
    case Source::kUnbound:
      return Refuse(rule_.rules.unbound, writer, step, lowest, highest, detail);
    case Source::kGone:
      return Refuse(rule_.rules.gone, writer, step, lowest, highest, detail);
  }
  return Verdict::kReject;
}

Verdict Admission::Disposal(Source from, WriterHandle writer, bool instance_alive,
                            const std::string& detail) {
  if (from == Source::kOther ||
      (from == Source::kUnbound && rule_.rules.unbound == Verdict::kRejectDeny)) {
    Reject(transport::kImpostor, detail);
    return Denied(Verdict::kRejectDeny, writer);
  }
  return instance_alive ? Verdict::kIgnore : Verdict::kOwnerGone;
}

void Admission::Reject(const std::string& reason, const std::string& detail) {
  log_.Count(topic_, reason, detail);
}

}  // namespace formation::nodes
