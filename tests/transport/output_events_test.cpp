// The events the world derives from a robot's consecutive outputs are the
// ones the simulator's team step emits: zone entered / left per obstacle on
// a change of the inside bit, a mode switch only with robots and after k = 0.
#include <gtest/gtest.h>

#include "formation_transport/convert.hpp"

namespace formation::transport {
namespace {

TEST(OutputEvents, OneEventPerChangedBitAndModeSwitch) {
  NavigationModel model;
  model.obstacles.resize(3);
  for (int j = 0; j < 3; ++j) model.obstacles[static_cast<size_t>(j)].id = 10 + j;
  formation_msgs_RobotOutput prev{}, now{};
  prev.inside_mask = 0b011;  // inside 10 and 11
  now.inside_mask = 0b110;   // left 10, still in 11, entered 12
  prev.mode = 0;
  now.mode = 2;
  std::vector<TeamEvent> events;
  AppendOutputEvents(model, true, 7, 4, prev, now, events);
  ASSERT_EQ(events.size(), 3u);
  EXPECT_EQ(events[0].kind, TeamEvent::Kind::kZoneLeft);
  EXPECT_EQ(events[0].obstacle_id, 10);
  EXPECT_EQ(events[1].kind, TeamEvent::Kind::kZoneEntered);
  EXPECT_EQ(events[1].obstacle_id, 12);
  EXPECT_EQ(events[2].kind, TeamEvent::Kind::kModeSwitch);
  EXPECT_EQ(events[2].from_mode, 0);
  EXPECT_EQ(events[2].to_mode, 2);
  for (const TeamEvent& e : events) {
    EXPECT_EQ(e.step, 7);
    EXPECT_EQ(e.robot_id, 4);
  }
  events.clear();
  AppendOutputEvents(model, false, 7, 4, now, now, events);  // nothing changed
  EXPECT_TRUE(events.empty());
  AppendOutputEvents(model, false, 7, 4, prev, now, events);  // navigation: no modes
  EXPECT_EQ(events.size(), 2u);
  events.clear();
  AppendOutputEvents(model, true, 0, 4, prev, prev, events);  // k = 0: no mode switch
  EXPECT_TRUE(events.empty());
}

}  // namespace
}  // namespace formation::transport
