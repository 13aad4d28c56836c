// The participant/port plan and the DDS-domain lock, against Cyclone DDS's
// port formula and flock's semantics.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <set>

#include "formation_launch/domain_lock.hpp"
#include "formation_launch/participant_plan.hpp"

namespace formation::launch {
namespace {

TEST(DiscoveryPort, FollowsCyclonesDefaultPortMapping) {
  // Cyclone's defaults (PortBase 7400, DomainGain 250, ParticipantGain 2,
  // offset d1 10): domain 0, participant 0 listens on 7410.
  EXPECT_EQ(DiscoveryPort(0, 0), 7410);
  EXPECT_EQ(DiscoveryPort(1, 0) - DiscoveryPort(0, 0), 250);
  EXPECT_EQ(DiscoveryPort(3, 5) - DiscoveryPort(3, 4), 2);
}

TEST(DiscoveryPort, TheHighestIndexStaysInItsDomainsBlock) {
  for (int d : {0, 1, 99, 229}) {
    // The data port of the last index is the last port before the next
    // domain's first (its multicast discovery port).
    EXPECT_EQ(DiscoveryPort(d, kMaxParticipantIndex) + 1, kBasePort + kDomainGain * (d + 1) - 1);
  }
  EXPECT_LE(DiscoveryPort(kLastDomain, kMaxParticipantIndex) + 1, 65535);
}

TEST(HighestDomainBelow, IsTheLastDomainWhosePortsFit) {
  for (int limit : {32768, 10000, 60999, 61000}) {
    for (int m : {0, 10, 119}) {
      const int d = HighestDomainBelow(limit, m);
      ASSERT_GE(d, 0);
      EXPECT_LT(DiscoveryPort(d, m) + 1, limit) << limit << " " << m;
      EXPECT_GE(DiscoveryPort(d + 1, m) + 1, limit) << limit << " " << m;
    }
  }
  EXPECT_EQ(HighestDomainBelow(7400, 0), -1);
}

TEST(ParticipantPlan, GivesEveryProcessOfAHostItsOwnIndex) {
  std::vector<int> ids;
  for (int i = 1; i <= 192; ++i) ids.push_back(i);
  for (int hosts : {1, 2, 3, 5}) {
    const ParticipantPlan plan = MakeParticipantPlan(ids, hosts);
    EXPECT_EQ(plan.per_host, (192 + hosts - 1) / hosts);
    std::set<std::pair<int, int>> taken;
    int robots = 0;
    for (const Placement& p : plan.processes) {
      EXPECT_TRUE(taken.insert({p.host, p.index}).second) << p.name << " on host " << p.host;
      EXPECT_GE(p.host, 0);
      EXPECT_LT(p.host, hosts);
      if (p.name.rfind("robot_", 0) == 0) {
        ++robots;
        EXPECT_GE(p.index, 2);  // 0 and 1: the world and the planner
      }
      if (plan.Fits()) {
        EXPECT_LE(p.index, plan.max_index) << p.name;
      }
    }
    EXPECT_EQ(robots, 192);
    EXPECT_EQ(plan.Of("world").index, 0);
    EXPECT_EQ(plan.Of("planner").index, 1);
    EXPECT_EQ(plan.Fits(), plan.per_host + 2 <= kMaxParticipantIndex);
  }
  EXPECT_FALSE(MakeParticipantPlan(ids, 1).Fits());  // 192 robots on one host: 195 indices
  EXPECT_TRUE(MakeParticipantPlan(ids, 2).Fits());
}

TEST(ParticipantPlan, KeepsSpareIndicesForTools) {
  const ParticipantPlan plan = MakeParticipantPlan({3, 7, 9}, 1);
  EXPECT_EQ(plan.Of("robot_9").index, 4);
  EXPECT_EQ(plan.Of("view").index, 5);
  EXPECT_EQ(plan.max_index, 3 + 2 + kSpareIndices);
  EXPECT_EQ(plan.TopPort(2), DiscoveryPort(2, plan.max_index) + 1);
  EXPECT_THROW(plan.Of("robot_1"), std::out_of_range);
}

class DomainLockTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char dir[] = "/tmp/formation_lock_test.XXXXXX";
    ASSERT_NE(::mkdtemp(dir), nullptr);
    dir_ = dir;
    const char* old = std::getenv("TMPDIR");
    old_ = old != nullptr ? old : "";
    had_ = old != nullptr;
    ::setenv("TMPDIR", dir_.c_str(), 1);
  }
  void TearDown() override {
    if (had_) {
      ::setenv("TMPDIR", old_.c_str(), 1);
    } else {
      ::unsetenv("TMPDIR");
    }
    std::filesystem::remove_all(dir_);
  }
  std::string dir_, old_;
  bool had_ = false;
};

TEST_F(DomainLockTest, ADomainIsHeldByOneLockAtATime) {
  EXPECT_EQ(DomainLockDirectory(), dir_ + "/formation_dds_domains");
  auto first = DomainLock::TryTake(5);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->domain(), 5);
  EXPECT_FALSE(DomainLock::TryTake(5));  // flock: another open file, refused even in this process
  first.reset();
  EXPECT_TRUE(DomainLock::TryTake(5));
}

TEST_F(DomainLockTest, TakeFreeSkipsHeldDomainsInEitherDirection) {
  auto five = DomainLock::TryTake(5);
  auto up = DomainLock::TakeFree(5, 7);
  ASSERT_TRUE(up);
  EXPECT_EQ(up->domain(), 6);
  auto down = DomainLock::TakeFree(7, 5);
  ASSERT_TRUE(down);
  EXPECT_EQ(down->domain(), 7);
  EXPECT_FALSE(DomainLock::TakeFree(5, 7));  // all three held
}

}  // namespace
}  // namespace formation::launch
