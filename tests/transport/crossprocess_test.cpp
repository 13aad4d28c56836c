// Two real processes over the loopback configuration: lockstep exchange,
// barrier, and detection of a kill -9'd robot through its writer's lease.
// The child is this binary re-executed with --echo-robot (see main.cpp).
#include <gtest/gtest.h>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include "test_util.hpp"

extern char** environ;

namespace formation::transport {
namespace testing {

// Lease used by both sides (they must agree, see qos.hpp).
constexpr dds::Duration kCrossLease = std::chrono::milliseconds(300);

// The child: a robot that answers every world tick with a RobotOutput whose
// nav_x_m is twice the x of its pose in the tick. Exits on step -1 or when no
// tick came for 10 s (so it never outlives a crashed parent for long).
int RunEchoRobot(dds_domainid_t domain, int32_t robot_id) {
  dds::Participant p(domain);
  auto tick_topic = MakeTopic<formation_msgs_WorldTick>(p, qos::WorldTick(kCrossLease));
  auto out_topic = MakeTopic<formation_msgs_RobotOutput>(p, qos::RobotOutput(kCrossLease));
  dds::Reader<formation_msgs_WorldTick> ticks(p, tick_topic, qos::WorldTick(kCrossLease));
  dds::Writer<formation_msgs_RobotOutput> outputs(p, out_topic, qos::RobotOutput(kCrossLease));
  Barrier barrier(p, Barrier::RobotNodeName(robot_id), "robot", robot_id);
  if (!ticks.WaitForMatched(1, std::chrono::seconds(10)) ||
      !outputs.WaitForMatched(1, std::chrono::seconds(10))) {
    std::fprintf(stderr, "echo robot: no world\n");
    return 3;
  }
  barrier.Announce();

  dds::ReadCondition data(ticks);
  dds::WaitSet waitset(p);
  waitset.Attach(data, 1);
  bool stop = false;
  while (!stop) {
    std::array<dds_attach_t, 1> triggered{};
    if (waitset.Wait(triggered, std::chrono::seconds(10)) == 0) return 4;
    ticks.Take(data, [&](const formation_msgs_WorldTick& tick, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      if (tick.step < 0) {
        stop = true;
        return;
      }
      formation_msgs_RobotOutput out{};
      out.robot_id = robot_id;
      out.step = tick.step;
      out.time_s = tick.time_s;
      out.nav_x_m = tick.robots._length > 0 ? 2.0 * tick.robots._buffer[0].x_m : 0.0;
      outputs.Write(out);
    });
  }
  return 0;
}

namespace {

using namespace std::chrono_literals;

class ChildProcess {
 public:
  explicit ChildProcess(const std::vector<std::string>& args) {
    std::vector<char*> argv;
    std::string self = "/proc/self/exe";
    argv.push_back(self.data());
    std::vector<std::string> copy = args;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int rc = posix_spawn(&pid_, "/proc/self/exe", nullptr, nullptr, argv.data(), environ);
    if (rc != 0) pid_ = -1;
  }
  ~ChildProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      Wait();
    }
  }
  pid_t pid() const { return pid_; }
  void Kill() { kill(pid_, SIGKILL); }
  int Wait() {
    int status = 0;
    if (pid_ > 0) waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }

 private:
  pid_t pid_ = -1;
};

TEST(CrossProcess, LockstepOverLoopbackThenKillIsDetectedWithinTheLease) {
  constexpr int32_t kRobot = 7;
  ChildProcess child({"--echo-robot", std::to_string(TestDomain()), std::to_string(kRobot)});
  ASSERT_GT(child.pid(), 0);

  dds::Participant p(TestDomain());
  auto tick_topic = MakeTopic<formation_msgs_WorldTick>(p, qos::WorldTick(kCrossLease));
  auto out_topic = MakeTopic<formation_msgs_RobotOutput>(p, qos::RobotOutput(kCrossLease));
  dds::Writer<formation_msgs_WorldTick> ticks(p, tick_topic, qos::WorldTick(kCrossLease));
  dds::Reader<formation_msgs_RobotOutput> outputs(p, out_topic, qos::RobotOutput(kCrossLease));
  Barrier barrier(p, "world", "world");
  const auto spawned = std::chrono::steady_clock::now();
  ASSERT_TRUE(ticks.WaitForMatched(1, 10s));
  ASSERT_TRUE(outputs.WaitForMatched(1, 10s));
  const auto matched = std::chrono::steady_clock::now();
  const auto missing = barrier.WaitForReady({"robot_7"}, 10s);
  ASSERT_TRUE(missing.empty()) << Barrier::FormatMissing(missing);
  std::printf("child matched after %.3f s, ready after %.3f s\n",
              std::chrono::duration<double>(matched - spawned).count(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - spawned).count());
  EXPECT_EQ(barrier.Ready().at("robot_7").pid, static_cast<int32_t>(child.pid()));

  formation_msgs_RobotPose pose{};
  pose.robot_id = kRobot;
  pose.active = true;
  formation_msgs_WorldTick tick{};
  tick.robots._buffer = &pose;
  tick.robots._length = tick.robots._maximum = 1;
  constexpr int64_t kSteps = 200;
  const auto start = std::chrono::steady_clock::now();
  for (int64_t step = 0; step < kSteps; ++step) {
    tick.step = step;
    tick.time_s = 0.01 * static_cast<double>(step);
    pose.x_m = 0.5 + static_cast<double>(step);
    ticks.Write(tick);
    bool answered = false;
    TakeWithin(p, outputs, 1, 5s,
               [&](const formation_msgs_RobotOutput& out, const dds_sample_info_t& info) {
                 if (!info.valid_data) return;
                 EXPECT_EQ(out.robot_id, kRobot);
                 EXPECT_EQ(out.step, step);
                 EXPECT_TRUE(BitEq(out.nav_x_m, 2.0 * pose.x_m));
                 answered = true;
               });
    ASSERT_TRUE(answered) << "no answer to step " << step;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("lockstep 1 world + 1 robot over loopback: %.0f steps/s\n",
              static_cast<double>(kSteps) / seconds);
  EXPECT_EQ(outputs.AliveWriterCount(), 1u);

  // kill -9: no dispose, no goodbye; only the 300 ms writer lease tells.
  const auto killed = std::chrono::steady_clock::now();
  child.Kill();
  child.Wait();
  dds_instance_state_t state = DDS_IST_ALIVE;
  TakeWithin(p, outputs, 1, 3s,
             [&](const formation_msgs_RobotOutput& out, const dds_sample_info_t& info) {
               if (!info.valid_data && out.robot_id == kRobot) state = info.instance_state;
             });
  const auto detected = std::chrono::steady_clock::now() - killed;
  // With the default writer_data_lifecycle (autodispose) Cyclone reports the
  // instance of a writer that lost its liveliness as DISPOSED, like a
  // graceful exit; the liveliness status tells the two apart.
  EXPECT_EQ(state, DDS_IST_NOT_ALIVE_DISPOSED);
  // The instance state and the liveliness status follow the same lease
  // expiry but are not updated at once: give the status a moment to follow
  // (on a loaded machine the instance can be disposed, yet still counted alive).
  dds_liveliness_changed_status_t live = outputs.Liveliness();
  for (int i = 0; i < 100 && live.alive_count != 0; ++i) {
    std::this_thread::sleep_for(10ms);
    live = outputs.Liveliness();
  }
  EXPECT_EQ(live.alive_count, 0u);
  EXPECT_LT(detected, 2s);
  std::printf(
      "kill -9 detected after %.3f s (lease 0.3 s): instance %s, alive %u, not alive %u, "
      "matched %u\n",
      std::chrono::duration<double>(detected).count(),
      std::string(dds::InstanceStateName(state)).c_str(), live.alive_count, live.not_alive_count,
      outputs.MatchedCount());
}

}  // namespace
}  // namespace testing
}  // namespace formation::transport
