// The start-up barrier.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <optional>
#include <thread>

#include "test_util.hpp"

namespace formation::transport {
namespace {

using namespace std::chrono_literals;
using testing::TestDomain;

TEST(Barrier, ReportsMissingNodes) {
  dds::Participant world_p(TestDomain());
  dds::Participant robot0_p(TestDomain());
  Barrier world(world_p, "world", "world");
  Barrier robot0(robot0_p, Barrier::RobotNodeName(0), "robot", 0);
  world.Announce();
  robot0.Announce();

  const std::set<std::string> expected{"world", "robot_0", "robot_3", "planner"};
  const auto start = std::chrono::steady_clock::now();
  const auto missing = world.WaitForReady(expected, 200ms);
  const auto waited = std::chrono::steady_clock::now() - start;
  EXPECT_EQ(missing, (std::vector<std::string>{"planner", "robot_3"}));
  EXPECT_EQ(Barrier::FormatMissing(missing), "missing: planner, robot_3");
  EXPECT_GE(waited, 190ms);
  EXPECT_LT(waited, 2s);

  ASSERT_EQ(world.Ready().count("robot_0"), 1u);
  const ReadyInfo& r0 = world.Ready().at("robot_0");
  EXPECT_EQ(r0.role, "robot");
  EXPECT_EQ(r0.robot_id, 0);
  EXPECT_EQ(r0.pid, static_cast<int32_t>(getpid()));
  EXPECT_EQ(world.Ready().at("world").robot_id, -1);
}

TEST(Barrier, CompletesWhenTheLastNodeAnnouncesAndForgetsWithdrawnOnes) {
  dds::Participant world_p(TestDomain());
  dds::Participant robot_p(TestDomain());
  Barrier world(world_p, "world", "world");
  world.Announce();
  std::optional<Barrier> robot3;
  robot3.emplace(robot_p, Barrier::RobotNodeName(3), "robot", 3);

  std::thread late([&] {
    std::this_thread::sleep_for(50ms);
    robot3->Announce();
  });
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(world.WaitForReady({"world", "robot_3"}, 5s).empty());
  EXPECT_LT(std::chrono::steady_clock::now() - start, 2s);
  late.join();

  robot3->Withdraw();
  EXPECT_EQ(world.WaitForReady({"world", "robot_3"}, 50ms), std::vector<std::string>{"robot_3"});
  robot3->Announce();
  EXPECT_TRUE(world.WaitForReady({"world", "robot_3"}, 2s).empty());
  robot3.reset();  // deleting its writer disposes its announcement
  EXPECT_EQ(world.WaitForReady({"robot_3"}, 50ms), std::vector<std::string>{"robot_3"});
}

// The coordinator may start after the nodes announced (TRANSIENT_LOCAL).
TEST(Barrier, LateCoordinatorSeesEarlierAnnouncements) {
  dds::Participant robot_p(TestDomain());
  Barrier robot1(robot_p, "robot_1", "robot", 1);
  robot1.Announce();
  dds::Participant world_p(TestDomain());
  Barrier world(world_p, "world", "world");
  EXPECT_TRUE(world.WaitForReady({"robot_1"}, 2s).empty());
}

TEST(Barrier, InterruptEndsTheWait) {
  dds::Participant p(TestDomain());
  Barrier world(p, "world", "world");
  std::vector<std::string> missing;
  std::thread waiter([&] { missing = world.WaitForReady({"robot_9"}, dds::kInfinite); });
  std::this_thread::sleep_for(30ms);
  world.Interrupt();
  waiter.join();
  EXPECT_EQ(missing, std::vector<std::string>{"robot_9"});
}

TEST(Barrier, RejectsOverlongNames) {
  dds::Participant p(TestDomain());
  EXPECT_THROW(Barrier(p, std::string(65, 'x'), "robot"), std::invalid_argument);
  EXPECT_THROW(Barrier(p, "", "robot"), std::invalid_argument);
  EXPECT_NO_THROW(Barrier(p, std::string(64, 'x'), "robot"));
}

}  // namespace
}  // namespace formation::transport
