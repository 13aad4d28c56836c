// LockstepCollector (the world's side of the lockstep) and, together with
// RobotExchange and RobotSoftware (the robots' side), a whole lockstep run
// in one process without DDS, checked against the simulator's StepTeam /
// StepRobotTeam bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <map>

#include "formation_io/scenario_file.hpp"
#include "formation_nodes/lockstep_collector.hpp"
#include "formation_nodes/robot_exchange.hpp"
#include "formation_transport/convert.hpp"
#include "formation_transport/hostile.hpp"

namespace formation::nodes {
namespace {

namespace tp = formation::transport;
using Taken = LockstepCollector::Taken;

Scenario Load(const std::string& name, double duration_s) {
  Scenario s = io::LoadScenario(std::string(FORMATION_SOURCE_DIR) + "/scenarios/" + name);
  s.duration_s = duration_s;
  return s;
}

/// An output of robot `id` for step `step` (content as a robot at rest).
formation_msgs_RobotOutput Output(const Scenario& s, int id, long long step, double x = 0.0) {
  AgentState agent = MakeAgentState(Vec2(x, 0.0));
  return tp::MakeRobotOutput(id, step, static_cast<double>(step) * s.navigation.sample_time_s,
                             agent, s.centre_initial, s.navigation, nullptr);
}

std::vector<int> Ids(const Scenario& s) {
  std::vector<int> ids;
  for (const RobotSpec& r : s.robots) ids.push_back(r.id);
  return ids;
}

// Any instants but zero (a zero last_heard means "never heard").
const Clock::time_point t0 = Clock::time_point{} + std::chrono::seconds(100);
const Clock::time_point t1 = t0 + std::chrono::seconds(10);

TEST(LockstepCollector, AnswersInAnyOrder) {
  const Scenario s = Load("fig2_n4_alpha1.yaml", 1.0);
  LockstepCollector c(s, {});
  std::vector<TeamEvent> events;
  c.BeginStep(0, events);
  std::vector<int> ids = Ids(s);
  ASSERT_GE(ids.size(), 3u);
  std::reverse(ids.begin(), ids.end());
  for (size_t i = 0; i < ids.size(); ++i) {
    EXPECT_FALSE(c.AllAnswered());
    EXPECT_EQ(c.Silent().size(), ids.size() - i);
    EXPECT_EQ(c.Accept(Output(s, ids[i], 0), t1), Taken::kAnswer);
  }
  EXPECT_TRUE(c.AllAnswered());
  EXPECT_TRUE(c.Silent().empty());
}

TEST(LockstepCollector, RepeatsOldAndFutureOutputsAreNotUsed) {
  const Scenario s = Load("fig2_n4_alpha1.yaml", 1.0);
  const int id = s.robots[0].id;
  LockstepCollector c(s, {});
  std::vector<TeamEvent> events;
  StepRecord record;
  c.BeginStep(0, events);
  for (int r : Ids(s)) c.Accept(Output(s, r, 0), t1);
  c.FinishStep(record, t1);
  c.BeginStep(1, events);
  EXPECT_EQ(c.Accept(Output(s, id, 1, 1.0), t1), Taken::kAnswer);
  // A repeat with other content: the first answer stays.
  EXPECT_EQ(c.Accept(Output(s, id, 1, 2.0), t1), Taken::kRepeat);
  EXPECT_EQ(c.Find(id)->now.nav_x_m, 1.0);
  // Lockstep: an old output is a repeat, not late.
  EXPECT_EQ(c.Accept(Output(s, id, 0), t1), Taken::kRepeat);
  EXPECT_EQ(c.Find(id)->late_samples, 0);
  // From the future: not used, counted.
  const int other = s.robots[1].id;
  EXPECT_EQ(c.Accept(Output(s, other, 2), t1), Taken::kFuture);
  EXPECT_EQ(c.Find(other)->rejected_samples, 1);
  EXPECT_FALSE(c.Find(other)->has_output);
}

TEST(LockstepCollector, RepeatBetweenFinishAndNextBeginIsNoAnswer) {
  // The world holds the run (a pause) after FinishStep(k): the robots'
  // repeats of step k arrive before BeginStep(k+1) and must not count as
  // answers of step k+1.
  const Scenario s = Load("fig2_n4_alpha1.yaml", 1.0);
  LockstepCollector c(s, {});
  std::vector<TeamEvent> events;
  StepRecord record;
  c.BeginStep(0, events);
  for (int r : Ids(s)) c.Accept(Output(s, r, 0, 1.0), t1);
  c.FinishStep(record, t1);
  for (int r : Ids(s)) EXPECT_EQ(c.Accept(Output(s, r, 0, 2.0), t1), Taken::kRepeat);
  c.BeginStep(1, events);
  EXPECT_FALSE(c.AllAnswered());
  for (int r : Ids(s)) EXPECT_FALSE(c.Find(r)->has_output);
  for (int r : Ids(s)) EXPECT_EQ(c.Accept(Output(s, r, 1, 3.0), t1), Taken::kAnswer);
  EXPECT_TRUE(c.AllAnswered());
  EXPECT_EQ(c.Find(s.robots[0].id)->prev.nav_x_m, 1.0);  // step 0's answer, not the repeat
}

TEST(LockstepCollector, RealTimeCountsLateAndHoldsTheLastCommand) {
  const Scenario s = Load("fig5_reverse_tracking.yaml", 1.0);
  const int id = s.robots[0].id;
  LockstepCollector c(s, {.realtime = true});
  std::vector<TeamEvent> events;
  StepRecord record;
  c.BeginStep(0, events);
  formation_msgs_RobotOutput out = Output(s, id, 0);
  out.tau_left_Nm = 0.25;
  c.Accept(out, t1);
  c.FinishStep(record, t1);
  c.BeginStep(1, events);
  EXPECT_EQ(c.Accept(Output(s, id, 0), t1), Taken::kLate);
  EXPECT_EQ(c.Find(id)->late_samples, 1);
  EXPECT_EQ(c.HoldMissing(), 1);
  EXPECT_EQ(c.Find(id)->late_samples, 2);
  EXPECT_TRUE(c.AllAnswered());
  EXPECT_EQ(c.Find(id)->now.tau_left_Nm, 0.25);  // the last command, held
}

TEST(LockstepCollector, LostRobotIsNotWaitedFor) {
  const Scenario s = Load("fig2_n4_alpha1.yaml", 1.0);
  const int lost_id = s.robots[1].id;
  LockstepCollector c(s, {});
  std::vector<TeamEvent> events;
  StepRecord record;
  c.BeginStep(0, events);
  for (int r : Ids(s)) c.Accept(Output(s, r, 0), t0);  // heard at t0
  c.FinishStep(record, t0);
  c.BeginStep(1, events);
  for (int r : Ids(s)) {
    if (r != lost_id) c.Accept(Output(s, r, 1), t1);
  }
  EXPECT_FALSE(c.AllAnswered());
  const std::optional<LostRobot> lost = c.WriterGone(lost_id, t1);
  ASSERT_TRUE(lost);
  EXPECT_EQ(lost->robot_id, lost_id);
  EXPECT_EQ(lost->step, 1);
  EXPECT_DOUBLE_EQ(lost->latency_s, 10.0);  // since its last output
  EXPECT_TRUE(c.AllAnswered());
  EXPECT_FALSE(c.Find(lost_id)->active);
  EXPECT_EQ(c.Find(lost_id)->pose.v_mps, 0.0);
  EXPECT_FALSE(c.WriterGone(lost_id, t1));  // once
  ASSERT_EQ(c.lost().size(), 1u);
  c.FinishStep(record, t1);
  // Navigation sample 2: the other robots only.
  EXPECT_EQ(record.team.size(), s.robots.size() - 1);
  for (const PeerState& p : record.team) EXPECT_NE(p.robot_id, lost_id);
}

TEST(LockstepCollector, RobotThatLeavesAfterAnsweringIsRecordedThenLost) {
  const Scenario s = Load("fig5_reverse_tracking.yaml", 1.0);
  ASSERT_EQ(s.robots.size(), 1u);
  const int id = s.robots[0].id;
  LockstepCollector c(s, {});
  std::vector<TeamEvent> events;
  StepRecord record;
  c.BeginStep(0, events);
  c.Accept(Output(s, id, 0), t1);
  EXPECT_FALSE(c.WriterGone(id, t1));  // it answered: it leaves after this step
  EXPECT_TRUE(c.Find(id)->active);
  c.FinishStep(record, t1);
  ASSERT_EQ(record.samples.size(), 1u);  // its sample of step 0 is recorded
  ASSERT_EQ(record.lost.size(), 1u);
  EXPECT_EQ(record.lost[0].step, 1);  // lost at the next sample
  EXPECT_FALSE(c.Find(id)->active);
  // After the last step there is no next sample to be lost at.
  LockstepCollector last(s, {});
  last.BeginStep(s.StepCount() - 1, events);
  last.Accept(Output(s, id, s.StepCount() - 1), t1);
  last.WriterGone(id, t1);
  last.FinishStep(record, t1);
  EXPECT_TRUE(record.lost.empty());
}

TEST(LockstepCollector, ScheduledFaultTakesEffectBeforeTheTick) {
  Scenario s = Load("fig2_n4_alpha1.yaml", 1.0);
  const int id = s.robots[2].id;
  s.faults = {{id, 0.05, FaultKind::kLeave}};  // sample 5
  LockstepCollector c(s, {});
  std::vector<TeamEvent> events;
  c.BeginStep(4, events);
  EXPECT_TRUE(events.empty());
  c.BeginStep(5, events);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, TeamEvent::Kind::kRobotLeft);
  EXPECT_EQ(events[0].robot_id, id);
  EXPECT_EQ(events[0].step, 5);
  std::vector<formation_msgs_RobotPose> poses;
  c.TickPoses(poses);
  for (const formation_msgs_RobotPose& p : poses) EXPECT_EQ(p.active, p.robot_id != id);
  for (int r : Ids(s)) {
    if (r != id) c.Accept(Output(s, r, 5), t1);
  }
  EXPECT_TRUE(c.AllAnswered());
}

// ---- A whole run without DDS ------------------------------------------------

void ExpectSameEvents(const std::vector<TeamEvent>& a, const std::vector<TeamEvent>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].kind, b[i].kind) << i;
    EXPECT_EQ(a[i].step, b[i].step) << i;
    EXPECT_EQ(a[i].robot_id, b[i].robot_id) << i;
    EXPECT_EQ(a[i].obstacle_id, b[i].obstacle_id) << i;
    EXPECT_EQ(a[i].from_mode, b[i].from_mode) << i;
    EXPECT_EQ(a[i].to_mode, b[i].to_mode) << i;
  }
}

void ExpectSamePose(const RobotState& a, const RobotState& b) {
  EXPECT_EQ(a.x_m, b.x_m);
  EXPECT_EQ(a.y_m, b.y_m);
  EXPECT_EQ(a.theta_rad, b.theta_rad);
  EXPECT_EQ(a.v_mps, b.v_mps);
  EXPECT_EQ(a.omega_radps, b.omega_radps);
}

void ExpectSameSample(const MemberSample& a, const MemberSample& b) {
  EXPECT_EQ(a.robot_id, b.robot_id);
  ExpectSamePose(a.pose, b.pose);
  EXPECT_EQ(a.nav.robot_id, b.nav.robot_id);
  EXPECT_EQ(a.nav.p_m, b.nav.p_m);
  EXPECT_EQ(a.nav.v_mps, b.nav.v_mps);
  EXPECT_EQ(a.centre_m, b.centre_m);
  EXPECT_EQ(a.zone_phase, b.zone_phase);
  EXPECT_EQ(a.out.reference.x_m, b.out.reference.x_m);
  EXPECT_EQ(a.out.reference.y_m, b.out.reference.y_m);
  EXPECT_EQ(a.out.reference.theta_rad, b.out.reference.theta_rad);
  EXPECT_EQ(a.out.tracking.mode, b.out.tracking.mode);
  EXPECT_EQ(a.out.tracking.rho_e_m, b.out.tracking.rho_e_m);
  EXPECT_EQ(a.out.tracking.phi_e_rad, b.out.tracking.phi_e_rad);
  EXPECT_EQ(a.out.tracking.theta_e_rad, b.out.tracking.theta_e_rad);
  EXPECT_EQ(a.out.tracking.torques.left_Nm, b.out.tracking.torques.left_Nm);
  EXPECT_EQ(a.out.tracking.torques.right_Nm, b.out.tracking.torques.right_Nm);
}

/// One world collector and one exchange + on-board software per robot,
/// passing ticks and outputs as DDS would (every output to the world and —
/// exchange direct — every peer, in reverse id order, each twice; exchange
/// relay: the tick carries the world's relay, checked as a robot checks it).
class InProcessRun {
 public:
  explicit InProcessRun(const Scenario& s)
      : s_(s), world_(s, {}), tick_check_(tp::WorldTickCheck(s)) {
    for (const RobotSpec& r : s.robots) {
      robots_.emplace(std::piecewise_construct, std::forward_as_tuple(r.id),
                      std::forward_as_tuple(s, r));
    }
  }

  /// Sample k: returns the world's events (faults first) and its record.
  void Step(long long k, std::vector<TeamEvent>& events, StepRecord& record) {
    events.clear();
    world_.BeginStep(k, events);
    world_.TickPoses(poses_);
    formation_msgs_WorldTick tick{};
    tick.step = k;
    tick.time_s = static_cast<double>(k) * s_.navigation.sample_time_s;
    tick.robots._length = tick.robots._maximum = static_cast<uint32_t>(poses_.size());
    tick.robots._buffer = poses_.data();
    const bool relay = s_.network.exchange == ExchangeMode::kRelay;
    if (relay) {
      world_.TickRelay(relayed_);
      tick.relayed._length = tick.relayed._maximum = static_cast<uint32_t>(relayed_.size());
      tick.relayed._buffer = relayed_.data();
    }
    ASSERT_TRUE(tick_check_(tick).ok()) << k;
    std::vector<formation_msgs_RobotOutput> outputs;
    for (auto& [id, robot] : robots_) {
      if (robot.left) continue;
      robot.exchange.OfferTick(tick);
      robot.exchange.OfferTick(tick);  // the world's repeat
      const RobotExchange::Start start = robot.exchange.TakePending(t1);
      if (start == RobotExchange::Start::kLeave) {
        robot.left = true;
        continue;
      }
      ASSERT_EQ(start, RobotExchange::Start::kAccepted);
      ASSERT_TRUE(robot.exchange.Exchange(robot.software.Published(), team_))
          << "robot " << id << " at " << k;
      outputs.push_back(robot.software.Step(k, robot.exchange.SelfPose(), team_));
      robot.exchange.Answered();
    }
    for (int repeat = 0; repeat < 2; ++repeat) {
      for (auto it = outputs.rbegin(); it != outputs.rend(); ++it) {
        const Taken taken = world_.Accept(*it, t1);
        EXPECT_EQ(taken, repeat == 0 ? Taken::kAnswer : Taken::kRepeat);
        if (relay) continue;  // the robots read no peer output
        for (auto& [id, robot] : robots_) {
          if (id != it->robot_id) robot.exchange.StorePeerOutput(*it);
        }
      }
    }
    ASSERT_TRUE(world_.AllAnswered());
    world_.FinishStep(record, t1);
  }

  const LockstepCollector& world() const { return world_; }

 private:
  struct Robot {
    Robot(const Scenario& s, const RobotSpec& r)
        : exchange(s, r.id, false), software(s, r, s.Onboard(), s.centre_initial) {}
    RobotExchange exchange;
    RobotSoftware software;
    bool left = false;
  };
  const Scenario& s_;
  LockstepCollector world_;
  std::map<int, Robot> robots_;
  std::function<tp::ContentVerdict(const formation_msgs_WorldTick&)> tick_check_;
  std::vector<formation_msgs_RobotPose> poses_;
  std::vector<formation_msgs_RelayedState> relayed_;
  std::vector<PeerState> team_;
};

/// The simulated radio of the radio variants (docs/radio.md): every part of
/// the channel at work in a short run.
RadioParams TestRadio(double range_m) {
  RadioParams radio;
  radio.enabled = true;
  radio.range_m = range_m;
  radio.loss_probability = 0.3;
  radio.latency_samples = 1;
  radio.seed = 3;
  radio.peer_timeout_s = 0.05;
  return radio;
}

/// With a radio, the channel really dropped and delayed messages.
void ExpectTheRadioWorked(const TeamRadio& radio) {
  if (!radio.enabled()) return;
  EXPECT_GT(RadioCounts::Total(radio.counts().lost), 0);
  EXPECT_GT(RadioCounts::Total(radio.counts().out_of_range), 0);
  EXPECT_GT(RadioCounts::Total(radio.counts().forgotten), 0);
}

void ExpectIntegratedRunIsTheSimulators(ExchangeMode exchange, bool radio = false) {
  Scenario s = Load("integrated_alpha3_obstacle.yaml", 3.0);
  s.network.exchange = exchange;
  if (radio) {
    s.network.radio = TestRadio(4.0);
    s.schedule.hold_s = 0.5;  // navigation steps (on what each robot heard) within the 3 s
  }
  s.faults = {{s.robots[1].id, 1.5, FaultKind::kLeave}};
  const OnboardModel onboard = s.Onboard();
  RobotTeamState sim = MakeRobotTeamState(s);
  std::vector<TeamEvent> sim_events, world_events;
  std::vector<MemberSample> sim_samples;
  StepRecord record;
  InProcessRun run(s);
  bool saw_fault = false;
  size_t compared = 0;
  for (long long k = 0; k < s.StepCount(); ++k) {
    StepRobotTeam(s, onboard, sim, sim_events, sim_samples);
    run.Step(k, world_events, record);
    if (::testing::Test::HasFatalFailure()) return;
    world_events.insert(world_events.end(), record.events.begin(), record.events.end());
    ExpectSameEvents(world_events, sim_events);
    saw_fault =
        saw_fault || std::any_of(world_events.begin(), world_events.end(), [](const TeamEvent& e) {
          return e.kind == TeamEvent::Kind::kRobotLeft;
        });
    ASSERT_EQ(record.samples.size(), sim_samples.size()) << k;
    for (size_t i = 0; i < sim_samples.size(); ++i) {
      ExpectSameSample(record.samples[i], sim_samples[i]);
      ++compared;
    }
    // The world's integration: the true poses of the next sample.
    for (const RobotMember& m : sim.members) {
      const RobotSlot* slot = run.world().Find(m.robot_id);
      EXPECT_EQ(slot->active, m.active);
      if (m.active) ExpectSamePose(slot->pose, m.pose);
    }
    if (::testing::Test::HasFailure()) FAIL() << "differs at sample " << k;
  }
  EXPECT_TRUE(saw_fault);
  ExpectTheRadioWorked(sim.radio);
  // Every robot until the fault, one fewer after it.
  const size_t n = s.robots.size();
  EXPECT_EQ(compared, 150 * n + 150 * (n - 1));
}

void ExpectNavigationRunIsTheSimulators(ExchangeMode exchange, bool radio = false) {
  Scenario s = Load("fig3_swarm_alpha1.yaml", 2.0);
  s.network.exchange = exchange;
  if (radio) s.network.radio = TestRadio(2.0);
  s.faults = {{s.robots.back().id, 1.0, FaultKind::kLeave}};
  TeamState sim = MakeTeamState(s);
  std::vector<TeamEvent> sim_events, world_events;
  StepRecord record;
  InProcessRun run(s);
  run.world().InitialSample(record);
  ASSERT_TRUE(record.has_navigation_sample);
  EXPECT_EQ(record.navigation_step, 0);
  auto expect_sample = [&](const StepRecord& r) {
    ASSERT_EQ(r.team.size(), sim.exchange.size());
    ASSERT_EQ(r.rows.size(), sim.exchange.size());
    for (size_t i = 0; i < r.team.size(); ++i) {
      EXPECT_EQ(r.team[i].robot_id, sim.exchange[i].robot_id);
      EXPECT_EQ(r.team[i].p_m, sim.exchange[i].p_m);
      EXPECT_EQ(r.team[i].v_mps, sim.exchange[i].v_mps);
    }
    size_t i = 0;
    for (const TeamMember& m : sim.members) {
      if (!m.active) continue;
      const io::TrajectoryRow expected = io::NavigationRow(
          s.navigation, static_cast<double>(r.navigation_step) * s.navigation.sample_time_s, m);
      EXPECT_EQ(r.rows[i].time_s, expected.time_s);
      EXPECT_EQ(r.rows[i].centre_p_m, expected.centre_p_m);
      EXPECT_EQ(r.rows[i].zone_phase, expected.zone_phase);
      ++i;
    }
  };
  expect_sample(record);
  for (long long k = 0; k < s.StepCount(); ++k) {
    StepTeam(s, sim, sim_events);
    run.Step(k, world_events, record);
    if (::testing::Test::HasFatalFailure()) return;
    world_events.insert(world_events.end(), record.events.begin(), record.events.end());
    ExpectSameEvents(world_events, sim_events);
    EXPECT_EQ(record.navigation_step, k + 1);
    expect_sample(record);
    if (::testing::Test::HasFailure()) FAIL() << "differs at sample " << k;
  }
  ExpectTheRadioWorked(sim.radio);
}

TEST(InProcessLockstep, IntegratedRunIsTheSimulatorsBitForBit) {
  ExpectIntegratedRunIsTheSimulators(ExchangeMode::kDirect);
}

TEST(InProcessLockstep, IntegratedRelayRunIsTheSimulatorsBitForBit) {
  ExpectIntegratedRunIsTheSimulators(ExchangeMode::kRelay);
}

TEST(InProcessLockstep, NavigationRunIsTheSimulatorsBitForBit) {
  ExpectNavigationRunIsTheSimulators(ExchangeMode::kDirect);
}

TEST(InProcessLockstep, NavigationRelayRunIsTheSimulatorsBitForBit) {
  ExpectNavigationRunIsTheSimulators(ExchangeMode::kRelay);
}

// The simulated radio in relay: each robot applies the channel to the
// relayed states (RobotExchange) and gets the simulator's member's bits.
TEST(InProcessLockstep, NavigationRelayRunWithARadioIsTheSimulatorsBitForBit) {
  ExpectNavigationRunIsTheSimulators(ExchangeMode::kRelay, /*radio=*/true);
}

TEST(InProcessLockstep, IntegratedRelayRunWithARadioIsTheSimulatorsBitForBit) {
  ExpectIntegratedRunIsTheSimulators(ExchangeMode::kRelay, /*radio=*/true);
}

}  // namespace
}  // namespace formation::nodes
