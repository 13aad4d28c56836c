// The decisions of the run control without DDS: who may control
// (ControlAllowed), the parameters (ApplyRunParameters, playback), and the
// world's clock (RunClock: hold, step, resume, pace).
#include <gtest/gtest.h>

#include <chrono>
#include <nlohmann/json.hpp>

#include "recording_player.hpp"
#include "run_control.hpp"
#include "run_control_service.hpp"

namespace formation {
namespace {

using spy::ControlAllowed;
using world::RunClock;

TEST(RunControl, OnlyLoopbackUnlessAllowed) {
  for (const char* a : {"127.0.0.1", "127.255.0.9", "::1", "::ffff:127.0.0.1"}) {
    EXPECT_TRUE(ControlAllowed(a, false)) << a;
  }
  for (const char* a : {"192.0.2.2", "10.0.0.1", "128.0.0.1", "::", "::2", "fe80::1",
                        "::ffff:10.0.0.1", "::ffff:128.0.0.1", "", "localhost", "127.0.0.1x"}) {
    EXPECT_FALSE(ControlAllowed(a, false)) << a;
    EXPECT_TRUE(ControlAllowed(a, true)) << a;
  }
}

TEST(RunControl, Parameters) {
  spy::RunControlState s;
  EXPECT_EQ(spy::ApplyRunParameters(R"([{"name":"run.paused","value":true}])", s), "");
  EXPECT_TRUE(s.paused);
  EXPECT_EQ(spy::ApplyRunParameters(
                R"([{"name":"run.step","value":2},{"name":"run.step","value":1}])", s),
            "");
  EXPECT_EQ(s.steps, 3);
  EXPECT_EQ(spy::ApplyRunParameters(R"([{"name":"run.pace","value":0.5}])", s), "");
  EXPECT_EQ(s.pace, 0.5);
  // Refused whole: nothing of a bad request is applied.
  for (const char* bad :
       {R"([{"name":"run.paused","value":false},{"name":"run.pace","value":-1}])",
        R"([{"name":"run.paused","value":1}])", R"([{"name":"run.step","value":0}])",
        R"([{"name":"run.step","value":1.5}])", R"([{"name":"run.nothing","value":1}])",
        R"({"name":"run.paused"})", R"([{"value":true}])"}) {
    const spy::RunControlState before = s;
    EXPECT_NE(spy::ApplyRunParameters(bad, s), "") << bad;
    EXPECT_EQ(s.paused, before.paused) << bad;
    EXPECT_EQ(s.steps, before.steps) << bad;
    EXPECT_EQ(s.pace, before.pace) << bad;
  }
  const auto all = nlohmann::json::parse(spy::RunParameterValues(s, ""));
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0]["name"], "run.paused");
  EXPECT_EQ(all[0]["value"], true);
  EXPECT_EQ(all[1]["value"], 3);
  const auto one = nlohmann::json::parse(spy::RunParameterValues(s, R"(["run.pace"])"));
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0]["value"], 0.5);
}

TEST(RunControl, PlaybackParameters) {
  spy::PlaybackState s;
  s.start_s = 0;
  s.end_s = 20;
  EXPECT_EQ(spy::ApplyPlaybackParameters(R"([{"name":"playback.time_s","value":25}])", s), "");
  EXPECT_EQ(s.time_s, 20);  // clamped to the recording
  EXPECT_EQ(spy::ApplyPlaybackParameters(R"([{"name":"playback.time_s","value":-3}])", s), "");
  EXPECT_EQ(s.time_s, 0);
  EXPECT_EQ(spy::ApplyPlaybackParameters(R"([{"name":"playback.speed","value":4}])", s), "");
  EXPECT_EQ(s.speed, 4);
  EXPECT_NE(spy::ApplyPlaybackParameters(R"([{"name":"playback.speed","value":0}])", s), "");
  EXPECT_NE(spy::ApplyPlaybackParameters(R"([{"name":"playback.end_s","value":3}])", s), "");
  EXPECT_EQ(s.speed, 4);
  EXPECT_EQ(s.end_s, 20);
}

formation_msgs_RunControl Control(bool paused, long long steps, double pace = -1) {
  formation_msgs_RunControl c{};
  c.paused = paused;
  c.steps = steps;
  c.pace = pace;
  return c;
}

TEST(RunClock, HoldStepResume) {
  RunClock c(0.01, 0);
  EXPECT_FALSE(c.Hold(1));     // not paused
  c.Apply(Control(false, 5));  // steps while running: dropped
  c.Apply(Control(true, 5));
  EXPECT_TRUE(c.Hold(2));
  EXPECT_TRUE(c.held());
  EXPECT_EQ(c.held_step(), 2);
  EXPECT_FALSE(c.Release());  // no step requested since the pause
  c.Apply(Control(true, 6));  // one step
  EXPECT_TRUE(c.Release());
  EXPECT_FALSE(c.held());
  EXPECT_TRUE(c.Hold(3));     // exactly one sample went
  c.Apply(Control(true, 8));  // two steps
  EXPECT_TRUE(c.Release());
  EXPECT_FALSE(c.Hold(4));
  EXPECT_TRUE(c.Hold(5));
  c.Apply(Control(true, 2));  // a new bridge counts from 2: nothing released
  EXPECT_FALSE(c.Release());
  c.Apply(Control(true, 3));
  EXPECT_TRUE(c.Release());
  EXPECT_TRUE(c.Hold(6));
  c.Apply(Control(false, 3));
  EXPECT_TRUE(c.Release());
  EXPECT_FALSE(c.Hold(7));
}

TEST(RunClock, PaceRebasedAfterHoldAndChange) {
  using Clock = RunClock::Clock;
  using std::chrono::milliseconds;
  RunClock c(0.01, 2.0);  // own pace 2: a sample every 5 ms
  const Clock::time_point t0{};
  EXPECT_EQ(c.Due(0, t0), t0);
  EXPECT_EQ(c.Due(10, t0), t0 + milliseconds(50));
  c.Apply(Control(false, 0, 0.5));  // pace 0.5: a sample every 20 ms, from the next tick on
  const Clock::time_point t1 = t0 + milliseconds(60);
  EXPECT_EQ(c.Due(11, t1), t1);
  EXPECT_EQ(c.Due(13, t1), t1 + milliseconds(40));
  c.Apply(Control(true, 0, 0.5));
  EXPECT_TRUE(c.Hold(14));
  c.Apply(Control(false, 0, 0.5));
  ASSERT_TRUE(c.Release());
  const Clock::time_point t2 = t1 + std::chrono::seconds(7);  // resumed 7 s later: no catching up
  EXPECT_EQ(c.Due(14, t2), t2);
  EXPECT_EQ(c.Due(15, t2), t2 + milliseconds(20));
  c.Apply(Control(false, 0, 0));  // unpaced
  EXPECT_EQ(c.Due(16, t2), t2);
  EXPECT_EQ(c.Due(1000, t2), t2);
  EXPECT_EQ(c.pace(), 0);
  c.Apply(Control(false, 0, -1));  // back to the own pace
  EXPECT_EQ(c.pace(), 2.0);
}

}  // namespace
}  // namespace formation
