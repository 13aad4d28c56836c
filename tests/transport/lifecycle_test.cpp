// Instance lifecycle, durability, matching and liveliness.
#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "test_util.hpp"

namespace formation::transport {
namespace {

using namespace std::chrono_literals;
using testing::TakeWithin;
using testing::TestDomain;

using testing::kTimeout;

struct Seen {
  int32_t robot_id;
  int64_t step;
  bool valid;
  dds_instance_state_t state;
};

class Lifecycle : public ::testing::Test {
 protected:
  dds::Participant pub_{TestDomain()};
  dds::Participant sub_{TestDomain()};
  dds::Topic<formation_msgs_RobotOutput> wtopic_ = MakeTopic<formation_msgs_RobotOutput>(pub_);
  dds::Topic<formation_msgs_RobotOutput> rtopic_ = MakeTopic<formation_msgs_RobotOutput>(sub_);

  std::vector<Seen> TakeAll(dds::Reader<formation_msgs_RobotOutput>& reader, std::size_t want) {
    std::vector<Seen> seen;
    TakeWithin(sub_, reader, want, kTimeout,
               [&](const formation_msgs_RobotOutput& s, const dds_sample_info_t& info) {
                 seen.push_back({s.robot_id, s.step, info.valid_data, info.instance_state});
               });
    return seen;
  }

  static formation_msgs_RobotOutput Output(int32_t robot_id, int64_t step) {
    formation_msgs_RobotOutput out{};
    out.robot_id = robot_id;
    out.step = step;
    return out;
  }
};

TEST_F(Lifecycle, KeyedDisposeReachesReaderAsNotAliveDisposed) {
  dds::Writer<formation_msgs_RobotOutput> writer(pub_, wtopic_, qos::RobotOutput());
  dds::Reader<formation_msgs_RobotOutput> reader(sub_, rtopic_, qos::RobotOutput());
  ASSERT_TRUE(writer.WaitForMatched(1, kTimeout));

  writer.Write(Output(3, 10));
  writer.Write(Output(4, 10));
  auto seen = TakeAll(reader, 2);
  ASSERT_EQ(seen.size(), 2u);
  for (const Seen& s : seen) {
    EXPECT_TRUE(s.valid);
    EXPECT_EQ(s.state, DDS_IST_ALIVE);
  }

  formation_msgs_RobotOutput key{};
  key.robot_id = 3;
  writer.Dispose(key);
  seen = TakeAll(reader, 1);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_FALSE(seen[0].valid);  // a state change: key only
  EXPECT_EQ(seen[0].robot_id, 3);
  EXPECT_EQ(seen[0].state, DDS_IST_NOT_ALIVE_DISPOSED);
  EXPECT_EQ(dds::InstanceStateName(seen[0].state), "disposed");

  // Robot 4 is untouched and can still be updated.
  writer.Write(Output(4, 11));
  EXPECT_TRUE(writer.WaitForAcks(kTimeout));
  seen = TakeAll(reader, 1);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].robot_id, 4);
  EXPECT_EQ(seen[0].step, 11);
  EXPECT_EQ(seen[0].state, DDS_IST_ALIVE);
}

// A writer that disappears without disposing (what a crash or an expired
// lease looks like) leaves its instances NOT_ALIVE_NO_WRITERS, and the
// reader's liveliness status counts it as gone.
TEST_F(Lifecycle, LostWriterShowsAsNoWritersAndLiveliness) {
  dds::Qos wqos = qos::RobotOutput(300ms);
  dds_qset_writer_data_lifecycle(wqos.get(), false);  // no auto-dispose: as a crash
  std::optional<dds::Writer<formation_msgs_RobotOutput>> writer;
  writer.emplace(pub_, wtopic_, wqos);
  dds::Reader<formation_msgs_RobotOutput> reader(sub_, rtopic_, qos::RobotOutput(300ms));
  ASSERT_TRUE(reader.WaitForMatched(1, kTimeout));
  writer->Write(Output(5, 1));
  ASSERT_EQ(TakeAll(reader, 1).size(), 1u);
  EXPECT_EQ(reader.AliveWriterCount(), 1u);
  const dds_instance_handle_t writer_handle = writer->entity().InstanceHandle();

  writer.reset();
  const auto seen = TakeAll(reader, 1);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_FALSE(seen[0].valid);
  EXPECT_EQ(seen[0].robot_id, 5);
  EXPECT_EQ(seen[0].state, DDS_IST_NOT_ALIVE_NO_WRITERS);
  const dds_liveliness_changed_status_t live = reader.Liveliness();
  EXPECT_EQ(live.alive_count, 0u);
  EXPECT_EQ(live.last_publication_handle, writer_handle);
  EXPECT_EQ(reader.MatchedCount(), 0u);
}

// Deleting a participant (the graceful shutdown path) disposes its instances.
TEST_F(Lifecycle, ParticipantDeletionDisposes) {
  dds::Writer<formation_msgs_RobotOutput> writer(pub_, wtopic_, qos::RobotOutput());
  dds::Reader<formation_msgs_RobotOutput> reader(sub_, rtopic_, qos::RobotOutput());
  ASSERT_TRUE(writer.WaitForMatched(1, kTimeout));
  writer.Write(Output(6, 1));
  ASSERT_EQ(TakeAll(reader, 1).size(), 1u);
  pub_.Delete();  // the writer object is now dangling: its destructor must cope
  const auto seen = TakeAll(reader, 1);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].robot_id, 6);
  EXPECT_EQ(seen[0].state, DDS_IST_NOT_ALIVE_DISPOSED);
  EXPECT_EQ(reader.AliveWriterCount(), 0u);
}

TEST(Durability, TransientLocalLateJoinerGetsObstaclesAndMission) {
  dds::Participant world(TestDomain());
  auto otopic = MakeTopic<formation_msgs_ObstacleSet>(world);
  auto mtopic = MakeTopic<formation_msgs_Mission>(world);
  dds::Writer<formation_msgs_ObstacleSet> owriter(world, otopic, qos::ObstacleSet());
  dds::Writer<formation_msgs_Mission> mwriter(world, mtopic, qos::Mission());

  std::vector<formation_msgs_Obstacle> obstacles(2);
  obstacles[0].id = 1;
  obstacles[1].id = 2;
  obstacles[1].shape = 1;
  obstacles[1].radius_m = 0.75;
  formation_msgs_ObstacleSet set{};
  set.obstacles._buffer = obstacles.data();
  set.obstacles._length = set.obstacles._maximum = 2;
  formation_msgs_Mission old_mission{};
  old_mission.valid_from_step = 0;
  formation_msgs_Mission mission{};
  mission.valid_from_step = 100;
  mission.alpha_m = 1.5;
  // Written before any reader exists; only the latest mission is kept.
  owriter.Write(set);
  mwriter.Write(old_mission);
  mwriter.Write(mission);

  dds::Participant late(TestDomain());
  auto lotopic = MakeTopic<formation_msgs_ObstacleSet>(late);
  auto lmtopic = MakeTopic<formation_msgs_Mission>(late);
  dds::Reader<formation_msgs_ObstacleSet> oreader(late, lotopic, qos::ObstacleSet());
  dds::Reader<formation_msgs_Mission> mreader(late, lmtopic, qos::Mission());

  std::size_t obstacle_sets = 0;
  TakeWithin(late, oreader, 1, kTimeout,
             [&](const formation_msgs_ObstacleSet& got, const dds_sample_info_t& info) {
               ASSERT_TRUE(info.valid_data);
               ASSERT_EQ(got.obstacles._length, 2u);
               EXPECT_EQ(got.obstacles._buffer[1].id, 2);
               EXPECT_EQ(got.obstacles._buffer[1].radius_m, 0.75);
               ++obstacle_sets;
             });
  EXPECT_EQ(obstacle_sets, 1u);
  std::vector<int64_t> missions;
  TakeWithin(late, mreader, 1, kTimeout,
             [&](const formation_msgs_Mission& got, const dds_sample_info_t& info) {
               ASSERT_TRUE(info.valid_data);
               EXPECT_EQ(got.alpha_m, 1.5);
               missions.push_back(got.valid_from_step);
             });
  EXPECT_EQ(missions, std::vector<int64_t>{100});
}

TEST(Durability, VolatileLateJoinerGetsNoOldTick) {
  dds::Participant world(TestDomain());
  auto topic = MakeTopic<formation_msgs_WorldTick>(world);
  dds::Writer<formation_msgs_WorldTick> writer(world, topic, qos::WorldTick());
  formation_msgs_WorldTick tick{};
  tick.step = 1;
  writer.Write(tick);

  dds::Participant late(TestDomain());
  auto ltopic = MakeTopic<formation_msgs_WorldTick>(late);
  dds::Reader<formation_msgs_WorldTick> reader(late, ltopic, qos::WorldTick());
  ASSERT_TRUE(reader.WaitForMatched(1, kTimeout));
  std::vector<int64_t> steps;
  auto record = [&](const formation_msgs_WorldTick& got, const dds_sample_info_t&) {
    steps.push_back(got.step);
  };
  EXPECT_EQ(TakeWithin(late, reader, 1, 100ms, record), 0u);
  tick.step = 2;
  writer.Write(tick);
  EXPECT_EQ(TakeWithin(late, reader, 1, kTimeout, record), 1u);
  EXPECT_EQ(steps, std::vector<int64_t>{2});
}

TEST(Matching, WaitForMatchedTimesOutWithoutPeer) {
  dds::Participant p(TestDomain());
  auto topic = MakeTopic<formation_msgs_WorldTick>(p);
  dds::Writer<formation_msgs_WorldTick> writer(p, topic, qos::WorldTick());
  dds::Reader<formation_msgs_WorldTick> reader(p, topic, qos::WorldTick());
  ASSERT_TRUE(writer.WaitForMatched(1, kTimeout));  // its own reader
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(writer.WaitForMatched(2, 150ms));
  const auto elapsed = std::chrono::steady_clock::now() - start;
  EXPECT_GE(elapsed, 140ms);
  EXPECT_LT(elapsed, 1s);
  EXPECT_EQ(writer.MatchedCount(), 1u);

  auto otopic = MakeTopic<formation_msgs_ObstacleSet>(p);
  dds::Reader<formation_msgs_ObstacleSet> lonely(p, otopic, qos::ObstacleSet());
  EXPECT_FALSE(lonely.WaitForMatched(1, 50ms));
  EXPECT_EQ(lonely.MatchedCount(), 0u);
}

TEST(Matching, WaitForMatchedWakesWhenPeerAppears) {
  dds::Participant p(TestDomain());
  auto topic = MakeTopic<formation_msgs_RobotOutput>(p);
  dds::Writer<formation_msgs_RobotOutput> writer(p, topic, qos::RobotOutput());
  std::optional<dds::Reader<formation_msgs_RobotOutput>> reader;
  std::thread late([&] {
    std::this_thread::sleep_for(50ms);
    reader.emplace(p, topic, qos::RobotOutput());
  });
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(writer.WaitForMatched(1, 5s));
  EXPECT_LT(std::chrono::steady_clock::now() - start, 2s);
  late.join();
}

// The pitfall of per-process lease defaults: a reader asking for a shorter
// lease than the writer offers never matches, silently except for the status.
TEST(Matching, MismatchedLeaseIsIncompatible) {
  dds::Participant a(TestDomain());
  dds::Participant b(TestDomain());
  auto atopic = MakeTopic<formation_msgs_WorldTick>(a);
  auto btopic = MakeTopic<formation_msgs_WorldTick>(b);
  dds::Writer<formation_msgs_WorldTick> writer(a, atopic, qos::WorldTick(2s));
  dds::Reader<formation_msgs_WorldTick> reader(b, btopic, qos::WorldTick(1s));
  EXPECT_FALSE(reader.WaitForMatched(1, 100ms));
  EXPECT_GE(reader.IncompatibleQos().total_count, 1u);
  EXPECT_GE(writer.IncompatibleQos().total_count, 1u);
  // The other way round (writer lease <= reader lease) is fine.
  dds::Reader<formation_msgs_WorldTick> relaxed(b, btopic, qos::WorldTick(3s));
  EXPECT_TRUE(relaxed.WaitForMatched(1, kTimeout));
}

TEST(Ownership, MoveAndDeleteOrder) {
  std::optional<dds::Participant> p(std::in_place, TestDomain());
  auto topic = MakeTopic<formation_msgs_WorldTick>(*p);
  dds::Writer<formation_msgs_WorldTick> writer(*p, topic, qos::WorldTick());
  const dds_entity_t handle = writer.Handle();
  dds::Writer<formation_msgs_WorldTick> moved(std::move(writer));
  EXPECT_EQ(moved.Handle(), handle);
  EXPECT_EQ(writer.Handle(), 0);  // NOLINT(bugprone-use-after-move): checks the moved-from state
  dds::Entity e;
  EXPECT_FALSE(e);
  EXPECT_NO_THROW(e.Delete());
  // Deleting the participant first: the children's destructors must not fail.
  p.reset();
  EXPECT_THROW(moved.Write(formation_msgs_WorldTick{}), dds::DdsError);
}

TEST(Ownership, WriterWithoutQosInheritsTopicQos) {
  dds::Participant p(TestDomain());
  auto topic = MakeTopic<formation_msgs_Mission>(p);
  dds::Writer<formation_msgs_Mission> writer(p, topic);
  dds::Qos got;
  dds::Check(dds_get_qos(writer.Handle(), got.get()), "dds_get_qos");
  dds_durability_kind_t durability{};
  ASSERT_TRUE(dds_qget_durability(got.get(), &durability));
  EXPECT_EQ(durability, DDS_DURABILITY_TRANSIENT_LOCAL);
}

}  // namespace
}  // namespace formation::transport
