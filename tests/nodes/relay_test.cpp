// Exchange relay without DDS: what the world relays in tick k
// (LockstepCollector::TickRelay: the outputs of step k-1 it accepted, the
// active robots only), the receive-path check of relayed states
// (transport::WorldTickCheck: unknown ids, duplicates, non-finite values,
// another step, not the tick's active robots), and a relay robot's exchange
// (RobotExchange: the team from the tick alone; a world of the other mode
// refused; relay refused with the real-time clock).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "formation_io/scenario_file.hpp"
#include "formation_nodes/lockstep_collector.hpp"
#include "formation_nodes/robot_exchange.hpp"
#include "formation_transport/convert.hpp"
#include "formation_transport/hostile.hpp"

namespace formation::nodes {
namespace {

namespace tp = formation::transport;
using Start = RobotExchange::Start;
using Taken = LockstepCollector::Taken;

const Clock::time_point kNow = Clock::time_point{} + std::chrono::seconds(100);

Scenario Load(const std::string& name, ExchangeMode exchange) {
  Scenario s = io::LoadScenario(std::string(FORMATION_SOURCE_DIR) + "/scenarios/" + name);
  s.network.exchange = exchange;
  return s;
}

/// An output of robot `id` for `step` with a recognisable navigation state.
formation_msgs_RobotOutput Output(const Scenario& s, int id, long long step, double x) {
  AgentState agent = MakeAgentState(Vec2(x, -x));
  agent.v_mps = Vec2(0.5 * x, 0.25);
  return tp::MakeRobotOutput(id, step, static_cast<double>(step) * s.navigation.sample_time_s,
                             agent, s.centre_initial, s.navigation, nullptr);
}

/// A tick as the world publishes it: poses and (relay) relayed states,
/// whose storage this holds.
struct Tick {
  std::vector<formation_msgs_RobotPose> poses;
  std::vector<formation_msgs_RelayedState> relayed;
  long long step = 0;

  static Tick Of(const LockstepCollector& c, bool relay) {
    Tick t;
    t.step = c.step();
    c.TickPoses(t.poses);
    if (relay) c.TickRelay(t.relayed);
    return t;
  }
  formation_msgs_WorldTick Message() {
    formation_msgs_WorldTick m{};
    m.step = step;
    m.robots._length = m.robots._maximum = static_cast<uint32_t>(poses.size());
    m.robots._buffer = poses.data();
    m.relayed._length = m.relayed._maximum = static_cast<uint32_t>(relayed.size());
    m.relayed._buffer = relayed.data();
    return m;
  }
};

class RelayTest : public ::testing::Test {
 protected:
  RelayTest() : s_(Load("fig2_n4_alpha1.yaml", ExchangeMode::kRelay)), world_(s_, {}) {}

  /// Step k of the world with every active robot answering Output(id, k, x0 + id).
  void RunStep(long long k, double x0) {
    std::vector<TeamEvent> events;
    world_.BeginStep(k, events);
    for (const RobotSlot& slot : world_.slots()) {
      if (slot.active) world_.Accept(Output(s_, slot.robot_id, k, x0 + slot.robot_id), kNow);
    }
    StepRecord record;
    world_.FinishStep(record, kNow);
  }

  Scenario s_;
  LockstepCollector world_;
};

TEST_F(RelayTest, TickZeroRelaysEveryRobotAtRestAtItsStartAsStepMinusOne) {
  std::vector<TeamEvent> events;
  world_.BeginStep(0, events);
  std::vector<formation_msgs_RelayedState> relayed;
  world_.TickRelay(relayed);
  ASSERT_EQ(relayed.size(), s_.robots.size());
  for (size_t i = 0; i < relayed.size(); ++i) {
    EXPECT_EQ(relayed[i].robot_id, s_.robots[i].id);
    EXPECT_EQ(relayed[i].step, -1);
    EXPECT_EQ(relayed[i].nav_x_m, s_.robots[i].position_m.x());
    EXPECT_EQ(relayed[i].nav_y_m, s_.robots[i].position_m.y());
    EXPECT_EQ(relayed[i].nav_vx_mps, 0.0);
    EXPECT_EQ(relayed[i].nav_vy_mps, 0.0);
  }
}

TEST_F(RelayTest, TickRelaysTheAcceptedOutputsOfThePreviousStepOnly) {
  RunStep(0, 10.0);
  std::vector<TeamEvent> events;
  world_.BeginStep(1, events);
  const int id = s_.robots[1].id;
  // What the world did not keep is not relayed: a repeat with other
  // content, and an output of a step not collected yet.
  EXPECT_EQ(world_.Accept(Output(s_, id, 1, 99.0), kNow), Taken::kAnswer);
  EXPECT_EQ(world_.Accept(Output(s_, id, 1, 98.0), kNow), Taken::kRepeat);
  EXPECT_EQ(world_.Accept(Output(s_, s_.robots[2].id, 2, 97.0), kNow), Taken::kFuture);
  std::vector<formation_msgs_RelayedState> relayed;
  world_.TickRelay(relayed);  // tick 1: the outputs of step 0
  ASSERT_EQ(relayed.size(), s_.robots.size());
  for (const formation_msgs_RelayedState& r : relayed) {
    const formation_msgs_RobotOutput expected = Output(s_, r.robot_id, 0, 10.0 + r.robot_id);
    EXPECT_EQ(r.step, 0);
    EXPECT_EQ(r.nav_x_m, expected.nav_x_m);
    EXPECT_EQ(r.nav_y_m, expected.nav_y_m);
    EXPECT_EQ(r.nav_vx_mps, expected.nav_vx_mps);
    EXPECT_EQ(r.nav_vy_mps, expected.nav_vy_mps);
    // The same bits as the peer entry direct mode takes from that output.
    const PeerState a = tp::PeerFromRelayed(r), b = tp::PeerFromOutput(expected);
    EXPECT_EQ(a.robot_id, b.robot_id);
    EXPECT_EQ(a.p_m, b.p_m);
    EXPECT_EQ(a.v_mps, b.v_mps);
  }
}

TEST_F(RelayTest, LostAndFaultyRobotsAreNotRelayed) {
  s_.faults = {{s_.robots[3].id, 0.02, FaultKind::kLeave}};  // sample 2
  LockstepCollector world(s_, {});
  std::vector<TeamEvent> events;
  StepRecord record;
  world.BeginStep(0, events);
  for (const RobotSpec& r : s_.robots) world.Accept(Output(s_, r.id, 0, 1.0), kNow);
  world.FinishStep(record, kNow);
  world.BeginStep(1, events);
  for (const RobotSpec& r : s_.robots) {
    if (r.id != s_.robots[0].id) world.Accept(Output(s_, r.id, 1, 2.0), kNow);
  }
  ASSERT_TRUE(world.WriterGone(s_.robots[0].id, kNow));  // lost before answering step 1
  world.FinishStep(record, kNow);
  world.BeginStep(2, events);  // robot 3's scheduled fault
  std::vector<formation_msgs_RelayedState> relayed;
  world.TickRelay(relayed);
  ASSERT_EQ(relayed.size(), 2u);
  EXPECT_EQ(relayed[0].robot_id, s_.robots[1].id);
  EXPECT_EQ(relayed[1].robot_id, s_.robots[2].id);
  Tick t = Tick::Of(world, true);
  EXPECT_TRUE(tp::WorldTickCheck(s_)(t.Message()).ok());
}

TEST_F(RelayTest, CheckAcceptsTheWorldsRelayAndATickWithoutOne) {
  RunStep(0, 1.0);
  std::vector<TeamEvent> events;
  world_.BeginStep(1, events);
  const auto check = tp::WorldTickCheck(s_);
  Tick relay = Tick::Of(world_, true);
  EXPECT_TRUE(check(relay.Message()).ok());
  Tick direct = Tick::Of(world_, false);
  EXPECT_TRUE(check(direct.Message()).ok());
}

TEST_F(RelayTest, CheckRejectsEveryMalformedRelay) {
  RunStep(0, 1.0);
  std::vector<TeamEvent> events;
  world_.BeginStep(1, events);
  const auto check = tp::WorldTickCheck(s_);
  const Tick good = Tick::Of(world_, true);
  const auto rejected = [&](auto edit) {
    Tick t = good;
    edit(t);
    return std::string(check(t.Message()).reason);
  };
  EXPECT_EQ(rejected([&](Tick& t) { t.relayed[1].robot_id = 999; }),
            "relayed state of an unknown robot");
  EXPECT_EQ(rejected([&](Tick& t) { t.relayed[1].robot_id = -5; }),
            "relayed state of an unknown robot");
  EXPECT_EQ(rejected([&](Tick& t) { t.relayed[2].robot_id = t.relayed[0].robot_id; }),
            "relayed state twice");
  EXPECT_EQ(rejected([&](Tick& t) { t.relayed.push_back(t.relayed[0]); }), "relayed state twice");
  EXPECT_EQ(rejected([&](Tick& t) {
              t.relayed[0].nav_vx_mps = std::numeric_limits<double>::quiet_NaN();
            }),
            "non-finite relayed state");
  EXPECT_EQ(
      rejected([&](Tick& t) { t.relayed[3].nav_y_m = -std::numeric_limits<double>::infinity(); }),
      "non-finite relayed state");
  EXPECT_EQ(rejected([&](Tick& t) { t.relayed[1].step = t.step; }),
            "relayed state of another step");
  EXPECT_EQ(rejected([&](Tick& t) { t.relayed[1].step = t.step - 2; }),
            "relayed state of another step");
  EXPECT_EQ(rejected([&](Tick& t) { t.relayed.pop_back(); }),
            "relayed states not those of the active robots");
  EXPECT_EQ(rejected([&](Tick& t) { t.poses[2].active = false; }),
            "relayed states not those of the active robots");
  EXPECT_EQ(rejected([&](Tick& t) { t.relayed.resize(kMaxRobots + 1, t.relayed[0]); }),
            "too many relayed states");
}

// The relayed-state check gives the same verdicts whether the scenario's ids
// are consecutive (indexed by offset) or sparse (looked up), and repeated
// calls on one thread do not see each other's marks.
TEST(RelayCheck, SameVerdictsForConsecutiveAndSparseIds) {
  for (const std::vector<int>& ids :
       {std::vector<int>{3, 4, 5, 6}, std::vector<int>{2, 7, 40, 41}}) {
    SCOPED_TRACE("ids " + std::to_string(ids.front()) + ".." + std::to_string(ids.back()));
    Tick t;
    t.step = 10;
    for (int id : ids) {
      t.poses.push_back({id, true, 0.0, 0.0, 0.0, 0.0, 0.0});
      t.relayed.push_back({id, 9, 0.0, 0.0, 0.0, 0.0});
    }
    const auto check = [&](Tick tick) { return tp::CheckRelayedStates(tick.Message(), ids); };
    for (int round = 0; round < 2; ++round) EXPECT_TRUE(check(t).ok());
    Tick edited = t;
    edited.relayed[1].robot_id = ids.back() + 1;  // just past the last id
    EXPECT_STREQ(check(edited).reason, "relayed state of an unknown robot");
    edited = t;
    edited.relayed[1].robot_id = ids.front() - 1;  // just before the first
    EXPECT_STREQ(check(edited).reason, "relayed state of an unknown robot");
    edited = t;
    edited.relayed[2].robot_id = ids[0];
    EXPECT_STREQ(check(edited).reason, "relayed state twice");
    edited = t;
    edited.relayed[3].step = 10;
    EXPECT_STREQ(check(edited).reason, "relayed state of another step");
    edited = t;
    edited.poses[1].active = false;
    EXPECT_STREQ(check(edited).reason, "relayed states not those of the active robots");
    edited = t;
    edited.relayed.pop_back();
    EXPECT_STREQ(check(edited).reason, "relayed states not those of the active robots");
    edited = t;
    edited.poses.push_back(edited.poses[0]);  // an active robot listed twice: the same set
    EXPECT_TRUE(check(edited).ok());
    EXPECT_TRUE(check(t).ok()) << "a rejected call left marks behind";
  }
}

// ---- A relay robot's exchange -------------------------------------------------

TEST_F(RelayTest, RobotTeamIsTheTicksRelayWithItsOwnEntry) {
  const int self = s_.robots[2].id;
  RobotExchange e(s_, self, false);
  EXPECT_TRUE(e.relay());
  std::vector<TeamEvent> events;
  world_.BeginStep(0, events);
  Tick t0 = Tick::Of(world_, true);
  RunStep(0, 5.0);
  world_.BeginStep(1, events);
  Tick t = Tick::Of(world_, true);
  e.OfferTick(t0.Message());
  ASSERT_EQ(e.TakePending(kNow), Start::kAccepted);
  std::vector<PeerState> team;
  const PeerState own{self, Vec2(7.0, 8.0), Vec2(0.5, 0.0)};
  ASSERT_TRUE(e.Exchange(own, team));
  e.Answered();
  e.OfferTick(t.Message());
  ASSERT_EQ(e.TakePending(kNow), Start::kAccepted);
  ASSERT_TRUE(e.Exchange(own, team));  // complete at once: no peer output read
  ASSERT_EQ(team.size(), s_.robots.size());
  for (size_t i = 0; i < team.size(); ++i) {
    if (i > 0) {
      EXPECT_LT(team[i - 1].robot_id, team[i].robot_id);
    }
    if (team[i].robot_id == self) {
      EXPECT_EQ(team[i].p_m, own.p_m);  // its own state, not the relayed copy
      EXPECT_EQ(team[i].v_mps, own.v_mps);
      continue;
    }
    const PeerState expected =
        tp::PeerFromOutput(Output(s_, team[i].robot_id, 0, 5.0 + team[i].robot_id));
    EXPECT_EQ(team[i].p_m, expected.p_m);
    EXPECT_EQ(team[i].v_mps, expected.v_mps);
  }
  // Peer outputs change nothing in relay.
  for (int id : e.PeerIds()) e.StorePeerOutput(Output(s_, id, 0, -50.0));
  std::vector<PeerState> again;
  ASSERT_TRUE(e.Exchange(own, again));
  for (size_t i = 0; i < team.size(); ++i) EXPECT_EQ(again[i].p_m, team[i].p_m);
  EXPECT_EQ(e.stale_peers(), 0);
}

// A world that relays the states in another order (descending here): the
// robot's team is the same, in ascending id, as from the world's own order.
TEST_F(RelayTest, RobotTeamIsInAscendingIdWhateverTheRelayOrder) {
  const int self = s_.robots[1].id;
  std::vector<TeamEvent> events;
  world_.BeginStep(0, events);
  Tick t0 = Tick::Of(world_, true);
  RunStep(0, 3.0);
  world_.BeginStep(1, events);
  const Tick sorted = Tick::Of(world_, true);
  Tick reversed = sorted;
  std::reverse(reversed.relayed.begin(), reversed.relayed.end());
  ASSERT_GT(reversed.relayed.front().robot_id, reversed.relayed.back().robot_id);
  ASSERT_TRUE(tp::WorldTickCheck(s_)(reversed.Message()).ok());  // a valid relay still
  const PeerState own{self, Vec2(-2.0, 4.0), Vec2(0.1, 0.2)};
  auto team_of = [&](Tick tick) {
    RobotExchange e(s_, self, false);
    e.OfferTick(t0.Message());
    EXPECT_EQ(e.TakePending(kNow), Start::kAccepted);
    std::vector<PeerState> team;
    EXPECT_TRUE(e.Exchange(own, team));
    e.Answered();
    e.OfferTick(tick.Message());
    EXPECT_EQ(e.TakePending(kNow), Start::kAccepted);
    EXPECT_TRUE(e.Exchange(own, team));
    return team;
  };
  const std::vector<PeerState> a = team_of(sorted), b = team_of(reversed);
  ASSERT_EQ(b.size(), s_.robots.size());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < b.size(); ++i) {
    EXPECT_EQ(b[i].robot_id, s_.robots[i].id);  // the scenario lists them ascending
    EXPECT_EQ(b[i].robot_id, a[i].robot_id);
    EXPECT_EQ(b[i].p_m, a[i].p_m);
    EXPECT_EQ(b[i].v_mps, a[i].v_mps);
    const PeerState want =
        b[i].robot_id == self
            ? own
            : tp::PeerFromOutput(Output(s_, b[i].robot_id, 0, 3.0 + b[i].robot_id));
    EXPECT_EQ(b[i].p_m, want.p_m);
    EXPECT_EQ(b[i].v_mps, want.v_mps);
  }
}

TEST_F(RelayTest, WorldOfTheOtherModeIsRefusedALeavingRobotIsNot) {
  std::vector<TeamEvent> events;
  world_.BeginStep(0, events);
  Tick relay = Tick::Of(world_, true), direct = Tick::Of(world_, false);
  RobotExchange relay_robot(s_, s_.robots[0].id, false);
  EXPECT_THROW(relay_robot.OfferTick(direct.Message()), std::runtime_error);
  const Scenario d = Load("fig2_n4_alpha1.yaml", ExchangeMode::kDirect);
  RobotExchange direct_robot(d, d.robots[0].id, false);
  EXPECT_FALSE(direct_robot.relay());
  EXPECT_THROW(direct_robot.OfferTick(relay.Message()), std::runtime_error);
  // A tick that shows the robot inactive is only a reason to leave.
  direct.poses[0].active = false;
  relay_robot.OfferTick(direct.Message());
  EXPECT_EQ(relay_robot.TakePending(kNow), Start::kLeave);
}

TEST_F(RelayTest, RelayIsRefusedWithTheRealTimeClock) {
  EXPECT_THROW(RobotExchange(s_, s_.robots[0].id, /*realtime=*/true), std::invalid_argument);
  Scenario s = s_;
  EXPECT_THROW(io::ApplyExchange(s, "", /*realtime=*/true), io::ScenarioError);
  EXPECT_NO_THROW(io::ApplyExchange(s, "direct", /*realtime=*/true));
  EXPECT_EQ(s.network.exchange, ExchangeMode::kDirect);
  EXPECT_NO_THROW(io::ApplyExchange(s, "relay", /*realtime=*/false));
  EXPECT_EQ(s.network.exchange, ExchangeMode::kRelay);
  EXPECT_THROW(io::ApplyExchange(s, "star", false), io::ScenarioError);
}

// ---- The scenario key ------------------------------------------------------------

std::string ErrorOf(const std::string& text) {
  try {
    io::ParseScenario(text, "net.yaml");
  } catch (const io::ScenarioError& e) {
    return e.what();
  }
  return "";
}

TEST(NetworkSection, ExchangeIsDirectByDefaultParsedAndValidatedLoudly) {
  const std::string base =
      "name: t\nduration_s: 1.0\nrobots:\n  - {id: 1, position_m: [0, 2]}\n"
      "  - {id: 2, position_m: [1, 2]}\n";
  EXPECT_EQ(io::ParseScenario(base, "ok.yaml").network.exchange, ExchangeMode::kDirect);
  EXPECT_EQ(io::ParseScenario(base + "network: {exchange: relay}\n", "ok.yaml").network.exchange,
            ExchangeMode::kRelay);
  EXPECT_EQ(io::ParseScenario(base + "network:\n  exchange: direct\n", "ok.yaml").network.exchange,
            ExchangeMode::kDirect);
  EXPECT_EQ(ErrorOf(base + "network: {exchange: star}\n"),
            "net.yaml:6:21: network.exchange: expected one of direct, relay, got star");
  EXPECT_EQ(ErrorOf(base + "network: {exchange: [relay]}\n"),
            "net.yaml:6:21: network.exchange: expected one of direct, relay");
  EXPECT_EQ(ErrorOf(base + "network: {exchang: relay}\n"),
            "net.yaml:6:11: network.exchang: unknown key exchang (did you mean exchange?)");
  EXPECT_NE(ErrorOf(base + "network: relay\n").find("network: expected a mapping"),
            std::string::npos);
}

}  // namespace
}  // namespace formation::nodes
