// Admission: who wrote a sample (owner / other / unbound / gone), what is
// accepted, and what is counted under which reason.
#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "formation_nodes/admission.hpp"
#include "formation_transport/convert.hpp"
#include "formation_transport/topic_names.hpp"

namespace formation::nodes {
namespace {

namespace tp = formation::transport;

ParticipantKey Key(std::uint8_t b) {
  ParticipantKey k{};
  k.fill(b);
  return k;
}

TEST(Classify, OwnerOtherUnboundGone) {
  EXPECT_EQ(Classify(Key(1), Key(1)), Source::kOwner);
  EXPECT_EQ(Classify(Key(2), Key(1)), Source::kOther);
  EXPECT_EQ(Classify(Key(2), std::nullopt), Source::kUnbound);
  EXPECT_EQ(Classify(std::nullopt, Key(1)), Source::kGone);
  EXPECT_EQ(Classify(std::nullopt, std::nullopt), Source::kGone);
}

TEST(OutsiderReason, ByStepAgainstTheWindow) {
  EXPECT_STREQ(OutsiderReason(4, 5, 7), tp::kStepFromPast);
  EXPECT_STREQ(OutsiderReason(8, 5, 7), tp::kStepFromFuture);
  for (long long step : {5, 6, 7}) EXPECT_STREQ(OutsiderReason(step, 5, 7), tp::kImpostor);
}

// The content verdict: a sample whose check passed is taken from anyone
// (who wrote it is Admission's business); a non-finite value only from the
// name's owner, on a topic whose rule takes it (a diverged robot); every
// other content fault from nobody.
TEST(RefusesContent, OnlyTheOwnersNonFiniteValuePasses) {
  using topic_rules::kMissionAtRobot;
  using topic_rules::kRobotOutputAtWorld;
  for (Source from : {Source::kOwner, Source::kOther, Source::kUnbound, Source::kGone}) {
    EXPECT_FALSE(RefusesContent(tp::kValidContent, from, kRobotOutputAtWorld));
    EXPECT_EQ(RefusesContent(tp::NonFinite(), from, kRobotOutputAtWorld), from != Source::kOwner);
    EXPECT_TRUE(RefusesContent(tp::NonFinite(), from, kMissionAtRobot)) << "not the mission's";
    for (const char* why : {"relayed state twice", "relayed state of an unknown robot",
                            tp::kImpostor, "non-finite"}) {
      EXPECT_TRUE(RefusesContent(tp::Malformed(why), from, kRobotOutputAtWorld)) << why;
    }
  }
}

// Decided by the verdict's kind, never by its text: a non-finite verdict
// reworded is still the owner's diverged state, and a malformed sample that
// happens to carry the non-finite reason's text is still refused.
TEST(RefusesContent, RewordingAReasonChangesNothing) {
  const TopicRule& rule = topic_rules::kRobotOutputAtWorld;
  const std::string reworded = std::string(tp::kNonFiniteValue) + " (NaN or infinity)";
  EXPECT_FALSE(RefusesContent(tp::NonFinite(reworded.c_str()), Source::kOwner, rule));
  EXPECT_FALSE(RefusesContent(tp::NonFinite("a value is not a number"), Source::kOwner, rule));
  EXPECT_TRUE(RefusesContent(tp::NonFinite("a value is not a number"), Source::kOther, rule));
  EXPECT_TRUE(RefusesContent(tp::Malformed(tp::kNonFiniteValue), Source::kOwner, rule));
  // Counted under whatever the reason says.
  tp::RejectionLog log;
  Admission a(rule, log);
  EXPECT_TRUE(a.RefuseContent(tp::NonFinite("a value is not a number"), Source::kOther));
  EXPECT_FALSE(a.RefuseContent(tp::NonFinite("a value is not a number"), Source::kOwner));
  EXPECT_EQ(a.Count("a value is not a number"), 1);
  EXPECT_EQ(log.Total(), 1);
}

// The checks give their kind: the owner's NaN output passes, the same
// output with an out-of-range enumeration (checked after the values) or
// an id out of range (checked before) does not.
TEST(RefusesContent, ByTheChecksOwnKinds) {
  const TopicRule& rule = topic_rules::kRobotOutputAtWorld;
  formation_msgs_RobotOutput out{};
  out.robot_id = 1;
  EXPECT_TRUE(tp::CheckRobotOutput(out).ok());
  out.nav_x_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(tp::CheckRobotOutput(out).kind, tp::ContentVerdict::Kind::kNonFinite);
  EXPECT_FALSE(RefusesContent(tp::CheckRobotOutput(out), Source::kOwner, rule));
  EXPECT_TRUE(RefusesContent(tp::CheckRobotOutput(out), Source::kOther, rule));
  out.robot_id = -1;
  EXPECT_EQ(tp::CheckRobotOutput(out).kind, tp::ContentVerdict::Kind::kMalformed);
  EXPECT_TRUE(RefusesContent(tp::CheckRobotOutput(out), Source::kOwner, rule));
  formation_msgs_WorldTick tick{};
  tick.time_s = std::numeric_limits<double>::infinity();  // the world's clock is never that
  EXPECT_TRUE(
      RefusesContent(tp::CheckWorldTick(tick), Source::kOwner, topic_rules::kWorldTickAtRobot));
}

// Where the rule denies, Admission denies the refused writer itself (the
// topic filter's Deny); where it does not (the mission: a restarted
// planner), it never does.
TEST(Admission, DeniesTheWriterItselfWhereTheRuleSays) {
  tp::RejectionLog log;
  std::vector<WriterHandle> denied;
  const auto deny = [&](WriterHandle w) { denied.push_back(w); };
  Admission outputs(topic_rules::kRobotOutputAtWorld, log, deny);
  EXPECT_EQ(outputs.Data(Source::kOwner, 11, 3, 3, 3), Verdict::kAccept);
  EXPECT_EQ(outputs.Data(Source::kGone, 12, 3, 3, 3), Verdict::kReject);
  EXPECT_TRUE(denied.empty());
  EXPECT_EQ(outputs.Data(Source::kOther, 13, 3, 3, 3), Verdict::kRejectDeny);
  EXPECT_EQ(outputs.Disposal(Source::kUnbound, 14, false), Verdict::kRejectDeny);
  EXPECT_EQ(denied, (std::vector<WriterHandle>{13, 14}));
  Admission missions(topic_rules::kMissionAtRobot, log, deny);
  EXPECT_EQ(missions.Data(Source::kOther, 15, 0, 0, 0), Verdict::kRejectDeny);
  EXPECT_EQ(denied.size(), 2u);
  EXPECT_EQ(missions.Count(tp::kImpostor), 1);
}

TEST(TopicRules, OwnerNames) {
  EXPECT_EQ(OwnerName(topic_rules::kWorldTickAtRobot), "world");
  EXPECT_EQ(OwnerName(topic_rules::kMissionAtRobot), "planner");
  EXPECT_EQ(OwnerName(topic_rules::kRobotOutputAtPeer, 7), "robot_7");
  EXPECT_EQ(OwnerName(topic_rules::kRobotOutputAtWorld, 7), tp::RobotNodeName(7));
}

TEST(Admission, OwnerAcceptedUncountedOtherCountedAndDenied) {
  tp::RejectionLog log;
  Admission a(topic_rules::kRobotOutputAtWorld, log);
  EXPECT_EQ(a.Data(Source::kOwner, 0, 3, 3, 3), Verdict::kAccept);
  EXPECT_EQ(log.Total(), 0);
  // Another participant: denied, counted by what is wrong with the sample.
  EXPECT_EQ(a.Data(Source::kOther, 0, 3, 3, 3), Verdict::kRejectDeny);
  EXPECT_EQ(a.Data(Source::kOther, 0, 1, 3, 3), Verdict::kRejectDeny);
  EXPECT_EQ(a.Data(Source::kOther, 0, 9, 3, 3), Verdict::kRejectDeny);
  EXPECT_EQ(a.Data(Source::kOther, 0, 9, 3, 3), Verdict::kRejectDeny);
  EXPECT_EQ(a.Count(tp::kImpostor), 1);
  EXPECT_EQ(a.Count(tp::kStepFromPast), 1);
  EXPECT_EQ(a.Count(tp::kStepFromFuture), 2);
  EXPECT_EQ(log.Total(), 4);
  // Counted under its own topic only.
  EXPECT_EQ(log.Get("formation/world_tick", tp::kImpostor), 0);
}

TEST(Admission, UnverifiedWritersAsTheRulesSay) {
  tp::RejectionLog log;
  // The world's default: an unbound name is an outsider's, a writer gone is
  // refused (counted) but not denied (it cannot write again).
  Admission world(topic_rules::kRobotOutputAtWorld, log);
  EXPECT_EQ(world.Data(Source::kUnbound, 0, 0, 0, 0), Verdict::kRejectDeny);
  EXPECT_EQ(world.Data(Source::kGone, 0, 0, 0, 0), Verdict::kReject);
  EXPECT_EQ(world.Count(tp::kImpostor), 2);
  // A robot keeps a peer's last outputs; it ignores a tick it cannot check.
  Admission peers(topic_rules::kRobotOutputAtPeer, log);
  EXPECT_EQ(peers.Data(Source::kUnbound, 0, 0, 0, 0), Verdict::kAccept);
  EXPECT_EQ(peers.Data(Source::kGone, 0, 0, 0, 0), Verdict::kAccept);
  Admission ticks(topic_rules::kWorldTickAtRobot, log);
  EXPECT_EQ(ticks.Data(Source::kUnbound, 0, 0, 0, 0), Verdict::kIgnore);
  EXPECT_EQ(ticks.Data(Source::kGone, 0, 0, 0, 0), Verdict::kIgnore);
  EXPECT_EQ(log.Total(), 2);  // nothing more counted
}

TEST(Admission, Disposals) {
  tp::RejectionLog log;
  Admission a(topic_rules::kRobotOutputAtWorld, log);
  // An outsider can dispose any instance: counted, denied, nothing else.
  EXPECT_EQ(a.Disposal(Source::kOther, 0, false), Verdict::kRejectDeny);
  EXPECT_EQ(a.Disposal(Source::kUnbound, 0, false), Verdict::kRejectDeny);
  EXPECT_EQ(a.Count(tp::kImpostor), 2);
  // The owner's writer (or one gone: it cannot be looked up any more) with
  // the instance not alive: the owner has gone.
  EXPECT_EQ(a.Disposal(Source::kOwner, 0, false), Verdict::kOwnerGone);
  EXPECT_EQ(a.Disposal(Source::kGone, 0, false), Verdict::kOwnerGone);
  EXPECT_EQ(a.Disposal(Source::kOwner, 0, true), Verdict::kIgnore);
  EXPECT_EQ(log.Total(), 2);
  // Rules that do not treat an unbound writer as another's.
  Admission peers(topic_rules::kRobotOutputAtPeer, log);
  EXPECT_EQ(peers.Disposal(Source::kUnbound, 0, false), Verdict::kOwnerGone);
}

TEST(Admission, RejectCountsAnyReason) {
  tp::RejectionLog log;
  Admission a(topic_rules::kMissionAtRobot, log);
  a.Reject("non-finite value");
  a.Reject("non-finite value", "detail");
  EXPECT_EQ(a.Count("non-finite value"), 2);
  EXPECT_EQ(log.Get("formation/mission", "non-finite value"), 2);
  EXPECT_EQ(log.Counts().at("formation/mission").at("non-finite value"), 2);
}

}  // namespace
}  // namespace formation::nodes
