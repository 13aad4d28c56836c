// Defences against hostile peers (hostile.hpp, Barrier binding): first come
// binds a name, a rebindable name moves on once its owner has left, a topic
// filter keeps invalid samples and denied writers out of the history, and
// rejections are counted per topic and reason.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "formation_transport/convert.hpp"
#include "test_util.hpp"

namespace formation::transport {
namespace {

using namespace std::chrono_literals;
using testing::TestDomain;

// Polls `barrier` until pred() or 5 s.
template <class F>
bool PollUntil(Barrier& barrier, F pred) {
  const auto give_up = std::chrono::steady_clock::now() + 5s;
  while (std::chrono::steady_clock::now() < give_up) {
    barrier.Poll();
    if (pred()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

TEST(Hostile, FirstAnnouncementBindsTheNameAndAnImpostorIsCounted) {
  dds::Participant world_p(TestDomain()), robot_p(TestDomain()), rogue_p(TestDomain());
  Barrier world(world_p, "world", "world");
  RejectionLog log;
  world.SetRejectionLog(&log);
  Barrier robot(robot_p, "robot_1", "robot", 1);
  robot.Announce();
  ASSERT_TRUE(PollUntil(world, [&] { return world.Owner("robot_1").has_value(); }));
  EXPECT_EQ(*world.Owner("robot_1"), robot.OwnKey());

  Barrier rogue(rogue_p, "robot_1", "robot", 1);
  rogue.Announce();
  ASSERT_TRUE(PollUntil(world, [&] { return log.Get(std::string(kReadyTopic), kImpostor) > 0; }));
  EXPECT_EQ(*world.Owner("robot_1"), robot.OwnKey()) << "a second announcer must not take the name";
  // The impostor's withdrawal does not remove the owner's announcement.
  rogue.Withdraw();
  std::this_thread::sleep_for(200ms);
  world.Poll();
  EXPECT_EQ(world.Ready().count("robot_1"), 1u);
}

TEST(Hostile, RebindableNameMovesToANewParticipantOnlyAfterTheOwnerLeft) {
  dds::Participant robot_p(TestDomain());
  Barrier robot(robot_p, "robot_1", "robot", 1);
  robot.AllowRebind("planner");
  auto old_p = std::make_unique<dds::Participant>(TestDomain());
  auto old_planner = std::make_unique<Barrier>(*old_p, "planner", "planner");
  old_planner->Announce();
  ASSERT_TRUE(PollUntil(robot, [&] { return robot.Owner("planner").has_value(); }));
  const ParticipantKey old_key = old_planner->OwnKey();
  EXPECT_EQ(*robot.Owner("planner"), old_key);

  dds::Participant new_p(TestDomain());
  Barrier new_planner(new_p, "planner", "planner");
  new_planner.Announce();
  std::this_thread::sleep_for(300ms);
  robot.Poll();
  EXPECT_EQ(*robot.Owner("planner"), old_key) << "taken over while the owner is still there";

  old_planner.reset();
  old_p.reset();  // the old planner leaves the domain
  ASSERT_TRUE(PollUntil(robot, [&] { return robot.Owner("planner") == new_planner.OwnKey(); }))
      << "the restarted planner never took the name over";
  EXPECT_EQ(robot.Ready().count("planner"), 1u);
}

TEST(Hostile, FilterKeepsInvalidSamplesAndDeniedWritersOutOfTheHistory) {
  dds::Participant sub_p(TestDomain()), pub_p(TestDomain());
  RejectionLog log;
  SampleFilter<formation_msgs_Mission> filter(std::string(kMissionTopic), log, CheckMission);
  auto topic = MakeTopic<formation_msgs_Mission>(sub_p);
  filter.Install(topic.Handle());
  dds::Reader<formation_msgs_Mission> reader(sub_p, topic, qos::MissionReader());
  auto pub_topic = MakeTopic<formation_msgs_Mission>(pub_p);
  dds::Writer<formation_msgs_Mission> good(pub_p, pub_topic, qos::Mission());
  dds::Writer<formation_msgs_Mission> bad(pub_p, pub_topic, qos::Mission());
  ASSERT_TRUE(reader.WaitForMatched(2, 5s));
  ASSERT_TRUE(good.WaitForMatched(1, 5s));
  ASSERT_TRUE(bad.WaitForMatched(1, 5s));

  formation_msgs_Mission valid{};
  valid.alpha_m = 3.0;
  valid.k_sk = 1.0;
  good.Write(valid);
  // Far more invalid samples than the reader's depth: without the filter
  // they would push the valid one out (keyless topic, one instance).
  formation_msgs_Mission invalid = valid;
  invalid.alpha_m = std::numeric_limits<double>::quiet_NaN();
  constexpr int kBad = 5 * qos::kHostileDepth;
  for (int i = 0; i < kBad; ++i) bad.Write(invalid);
  ASSERT_TRUE(good.WaitForAcks(5s));
  ASSERT_TRUE(bad.WaitForAcks(5s));

  std::vector<double> alphas;
  dds_instance_handle_t good_handle = 0;
  reader.Take([&](const formation_msgs_Mission& m, const dds_sample_info_t& info) {
    if (!info.valid_data) return;
    alphas.push_back(m.alpha_m);
    good_handle = info.publication_handle;
  });
  ASSERT_EQ(alphas, std::vector<double>{3.0});
  EXPECT_EQ(log.Get(std::string(kMissionTopic), "non-finite value"), kBad);

  // A denied writer's valid samples are dropped too, and counted.
  filter.Deny(good_handle);
  good.Write(valid);
  ASSERT_TRUE(good.WaitForAcks(5s));
  std::size_t taken = reader.Take([](const formation_msgs_Mission&, const dds_sample_info_t&) {});
  EXPECT_EQ(taken, 0u);
  EXPECT_EQ(log.Get(std::string(kMissionTopic), kImpostor), 1);
  EXPECT_NE(log.Json().find("\"formation/mission\": {\"impostor\": 1, \"non-finite value\": " +
                            std::to_string(kBad) + "}"),
            std::string::npos)
      << log.Json();
}

// A robot's tick reader: WriterFilter (no content check before the
// history) and a listener that takes and checks each tick on arrival. A
// flood of invalid ticks, far deeper than the history, never pushes a valid
// tick out before it is taken; a denied writer's ticks are dropped unseen.
TEST(Hostile, WriterFilterWithATakingListenerKeepsEveryValidTick) {
  dds::Participant sub_p(TestDomain()), pub_p(TestDomain());
  RejectionLog log;
  WriterFilter filter(std::string(kWorldTickTopic), log);
  auto topic = MakeTopic<formation_msgs_WorldTick>(sub_p, qos::WorldTick());
  filter.Install(topic.Handle());
  dds::Reader<formation_msgs_WorldTick> reader(sub_p, topic, qos::WorldTickReader());
  auto pub_topic = MakeTopic<formation_msgs_WorldTick>(pub_p, qos::WorldTick());
  dds::Writer<formation_msgs_WorldTick> good(pub_p, pub_topic, qos::WorldTick());
  dds::Writer<formation_msgs_WorldTick> bad(pub_p, pub_topic, qos::WorldTick());
  ASSERT_TRUE(reader.WaitForMatched(2, 5s));
  ASSERT_TRUE(good.WaitForMatched(1, 5s));
  ASSERT_TRUE(bad.WaitForMatched(1, 5s));

  std::mutex mutex;
  std::vector<long long> valid_steps;
  int invalid = 0;
  dds_instance_handle_t good_handle = 0;
  auto take = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    reader.Take([&](const formation_msgs_WorldTick& t, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (!CheckWorldTick(t).ok()) {
        ++invalid;
        return;
      }
      valid_steps.push_back(t.step);
      good_handle = info.publication_handle;
    });
  };
  std::optional<dds::DataListener> listener(std::in_place, reader.Handle(), take);
  formation_msgs_WorldTick tick{};
  formation_msgs_WorldTick garbage{};
  garbage.time_s = std::numeric_limits<double>::quiet_NaN();
  constexpr int kTicks = 20, kBadPerTick = 5 * qos::kHostileDepth;
  for (int k = 0; k < kTicks; ++k) {
    tick.step = k;
    tick.time_s = 0.01 * k;
    good.Write(tick);
    for (int i = 0; i < kBadPerTick; ++i) bad.Write(garbage);
  }
  ASSERT_TRUE(good.WaitForAcks(5s));
  ASSERT_TRUE(bad.WaitForAcks(5s));
  const auto give_up = std::chrono::steady_clock::now() + 5s;
  while (std::chrono::steady_clock::now() < give_up) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (static_cast<int>(valid_steps.size()) == kTicks) break;
    }
    std::this_thread::sleep_for(10ms);
  }
  {
    std::lock_guard<std::mutex> lock(mutex);
    std::vector<long long> expected;
    for (int k = 0; k < kTicks; ++k) expected.push_back(k);
    EXPECT_EQ(valid_steps, expected) << "a valid tick was pushed out by the flood";
    EXPECT_EQ(invalid, kTicks * kBadPerTick) << "the filter must not check content";
  }
  // A denied writer's ticks never reach the reader, and are counted.
  filter.Deny(good_handle);
  good.Write(tick);
  ASSERT_TRUE(good.WaitForAcks(5s));
  std::this_thread::sleep_for(100ms);
  listener.reset();
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_EQ(static_cast<int>(valid_steps.size()), kTicks);
  EXPECT_EQ(log.Get(std::string(kWorldTickTopic), kImpostor), 1);
}

TEST(Hostile, WriterDirectoryNamesTheWritersParticipant) {
  dds::Participant sub_p(TestDomain()), pub_p(TestDomain());
  Barrier pub_barrier(pub_p, "planner", "planner");  // for its OwnKey
  auto topic = MakeTopic<formation_msgs_Mission>(sub_p);
  dds::Reader<formation_msgs_Mission> reader(sub_p, topic, qos::MissionReader());
  auto pub_topic = MakeTopic<formation_msgs_Mission>(pub_p);
  dds::Writer<formation_msgs_Mission> writer(pub_p, pub_topic, qos::Mission());
  ASSERT_TRUE(reader.WaitForMatched(1, 5s));
  EXPECT_EQ(WriterDirectory::MatchedParticipants(reader.Handle()),
            std::set<ParticipantKey>{pub_barrier.OwnKey()});
  EXPECT_EQ(WriterDirectory::MatchedSubscribers(writer.Handle()).count(pub_barrier.OwnKey()), 0u);
  formation_msgs_Mission m{};
  m.alpha_m = 1.0;
  m.k_sk = 1.0;
  writer.Write(m);
  WriterDirectory directory;
  const std::size_t n = testing::TakeWithin(
      sub_p, reader, 1, 5s, [&](const formation_msgs_Mission&, const dds_sample_info_t& info) {
        EXPECT_EQ(directory.Lookup(reader.Handle(), info.publication_handle), pub_barrier.OwnKey());
      });
  EXPECT_EQ(n, 1u);
  EXPECT_FALSE(directory.Lookup(reader.Handle(), 12345).has_value());
}

TEST(Hostile, RejectionLogSummarisesPerTopicAndReason) {
  RejectionLog log(1h);
  EXPECT_EQ(log.Summary(), "none");
  EXPECT_EQ(log.Json(), "{}");
  for (int i = 0; i < 3; ++i) log.Count("formation/b", "x");
  log.Count("formation/a", "y");
  log.Count("formation/b", "w");
  EXPECT_EQ(log.Total(), 5);
  EXPECT_EQ(log.Summary(), "formation/a: y 1; formation/b: w 1, x 3");
  EXPECT_EQ(log.Json(), "{\"formation/a\": {\"y\": 1}, \"formation/b\": {\"w\": 1, \"x\": 3}}");
}

}  // namespace
}  // namespace formation::transport
