// RobotExchange: the pending tick (newest wins, repeats ignored, leaving,
// broken lockstep), the exchange of a step (complete only with every active
// peer's output of step k-1, in any order; a peer gone gives its latest
// state), and the peer history.
#include <gtest/gtest.h>

#include "formation_io/scenario_file.hpp"
#include "formation_nodes/robot_exchange.hpp"
#include "formation_transport/convert.hpp"

namespace formation::nodes {
namespace {

namespace tp = formation::transport;
using Start = RobotExchange::Start;

const std::chrono::steady_clock::time_point kNow{};

class RobotExchangeTest : public ::testing::Test {
 protected:
  RobotExchangeTest()
      : s_(io::LoadScenario(std::string(FORMATION_SOURCE_DIR) + "/scenarios/fig2_n4_alpha1.yaml")) {
    for (const RobotSpec& r : s_.robots) {
      poses_.push_back({r.id, true, r.position_m.x(), r.position_m.y(), r.heading_rad, 0.0, 0.0});
    }
    self_ = s_.robots[0].id;
  }

  formation_msgs_WorldTick Tick(long long step) {
    formation_msgs_WorldTick t{};
    t.step = step;
    t.time_s = static_cast<double>(step) * s_.navigation.sample_time_s;
    t.robots._length = t.robots._maximum = static_cast<uint32_t>(poses_.size());
    t.robots._buffer = poses_.data();
    return t;
  }

  formation_msgs_RobotOutput Output(int id, long long step, double x) {
    return tp::MakeRobotOutput(id, step, 0.0, MakeAgentState(Vec2(x, 1.0)), s_.centre_initial,
                               s_.navigation, nullptr);
  }

  /// Accepts tick k, answering it at once.
  void Answer(RobotExchange& e, long long k) {
    e.OfferTick(Tick(k));
    ASSERT_EQ(e.TakePending(kNow), Start::kAccepted);
  }

  Scenario s_;
  std::vector<formation_msgs_RobotPose> poses_;
  int self_ = 0;
};

TEST_F(RobotExchangeTest, NewestPendingTickWinsRepeatsIgnored) {
  RobotExchange e(s_, self_, /*realtime=*/true);
  EXPECT_EQ(e.TakePending(kNow), Start::kNone);
  e.OfferTick(Tick(3));
  e.OfferTick(Tick(2));  // older than the pending one
  ASSERT_EQ(e.TakePending(kNow), Start::kAccepted);
  EXPECT_EQ(e.last_tick(), 3);
  e.OfferTick(Tick(3));  // a repeat of the accepted one
  EXPECT_EQ(e.TakePending(kNow), Start::kNone);
}

TEST_F(RobotExchangeTest, LockstepRefusesASkippedTick) {
  RobotExchange e(s_, self_, false);
  Answer(e, 0);
  e.Answered();
  e.OfferTick(Tick(2));
  EXPECT_THROW(e.TakePending(kNow), std::runtime_error);
}

TEST_F(RobotExchangeTest, TickWithoutThisRobotOrShowingItInactive) {
  RobotExchange e(s_, self_, false);
  poses_[0].active = false;
  e.OfferTick(Tick(0));
  EXPECT_EQ(e.TakePending(kNow), Start::kLeave);
  RobotExchange stranger(s_, 999, false);
  stranger.OfferTick(Tick(0));
  EXPECT_THROW(stranger.TakePending(kNow), std::runtime_error);
}

TEST_F(RobotExchangeTest, FirstExchangeIsTheTicksPosesAtRest) {
  RobotExchange e(s_, self_, false);
  Answer(e, 0);
  const PeerState self{self_, Vec2(7.0, 8.0), Vec2(0.5, 0.0)};
  std::vector<PeerState> team;
  ASSERT_TRUE(e.Exchange(self, team));
  ASSERT_EQ(team.size(), s_.robots.size());
  for (size_t i = 0; i < team.size(); ++i) {
    if (i > 0) {
      EXPECT_LT(team[i - 1].robot_id, team[i].robot_id);
    }
    if (team[i].robot_id == self_) {
      EXPECT_EQ(team[i].p_m, self.p_m);  // its own state, not the tick's
      continue;
    }
    EXPECT_EQ(team[i].v_mps, Vec2::Zero());
  }
}

TEST_F(RobotExchangeTest, WaitsForEveryActivePeersPreviousStepInAnyOrder) {
  RobotExchange e(s_, self_, false);
  Answer(e, 0);
  e.Answered();
  Answer(e, 1);
  const PeerState self{self_, Vec2(7.0, 8.0), Vec2::Zero()};
  std::vector<PeerState> team;
  std::vector<int> peers = e.PeerIds();
  ASSERT_EQ(peers.size(), s_.robots.size() - 1);
  // Outputs of other steps do not complete step 1's exchange.
  for (int id : peers) e.StorePeerOutput(Output(id, 1, 50.0));
  EXPECT_FALSE(e.Exchange(self, team));
  for (auto it = peers.rbegin(); it != peers.rend(); ++it) {
    EXPECT_FALSE(e.Exchange(self, team));
    EXPECT_FALSE(e.SilentPeer().empty());
    e.StorePeerOutput(Output(*it, 0, 10.0 + *it));
  }
  ASSERT_TRUE(e.Exchange(self, team));
  EXPECT_TRUE(e.SilentPeer().empty());
  for (const PeerState& p : team) {
    if (p.robot_id != self_) {
      EXPECT_EQ(p.p_m.x(), 10.0 + p.robot_id);  // step 0's, not step 1's
    }
  }
  EXPECT_EQ(e.stale_peers(), 0);
}

TEST_F(RobotExchangeTest, InactivePeerIsNotWaitedForAndLeavesTheTeam) {
  RobotExchange e(s_, self_, false);
  Answer(e, 0);
  e.Answered();
  poses_[1].active = false;
  Answer(e, 1);
  for (size_t i = 2; i < poses_.size(); ++i) e.StorePeerOutput(Output(poses_[i].robot_id, 0, 1.0));
  std::vector<PeerState> team;
  ASSERT_TRUE(e.Exchange({self_, Vec2::Zero(), Vec2::Zero()}, team));
  EXPECT_EQ(team.size(), s_.robots.size() - 1);
  for (const PeerState& p : team) EXPECT_NE(p.robot_id, poses_[1].robot_id);
}

TEST_F(RobotExchangeTest, PeerGoneGivesItsLatestStateCountedStale) {
  RobotExchange e(s_, self_, false);
  const int gone = poses_[1].robot_id;
  Answer(e, 0);
  e.Answered();
  Answer(e, 1);
  e.Answered();
  Answer(e, 2);
  e.StorePeerOutput(Output(gone, 0, 3.0));  // it never sent step 1's
  for (size_t i = 2; i < poses_.size(); ++i) e.StorePeerOutput(Output(poses_[i].robot_id, 1, 1.0));
  std::vector<PeerState> team;
  EXPECT_FALSE(e.Exchange({self_, Vec2::Zero(), Vec2::Zero()}, team));
  e.PeerGone(gone);
  ASSERT_TRUE(e.Exchange({self_, Vec2::Zero(), Vec2::Zero()}, team));
  EXPECT_EQ(e.stale_peers(), 1);
  for (const PeerState& p : team) {
    if (p.robot_id == gone) {
      EXPECT_EQ(p.p_m.x(), 3.0);
    }
  }
}

TEST(PeerHistory, KeepsTheLastDepthStepsOnly) {
  PeerHistory h;
  EXPECT_EQ(h.Latest(), nullptr);
  for (long long step = 0; step < 6; ++step) {
    formation_msgs_RobotOutput o{};
    o.step = step;
    h.Store(o);
  }
  EXPECT_EQ(h.latest_step, 5);
  ASSERT_NE(h.Latest(), nullptr);
  EXPECT_EQ(h.Latest()->step, 5);
  for (long long step = 6 - PeerHistory::kDepth; step < 6; ++step) EXPECT_NE(h.Find(step), nullptr);
  EXPECT_EQ(h.Find(1), nullptr);  // overwritten by step 1 + kDepth
  EXPECT_EQ(h.Find(6), nullptr);
  h.gone = true;
  h.Store(h.outputs[0]);
  EXPECT_FALSE(h.gone);  // a new sample: back
}

}  // namespace
}  // namespace formation::nodes
