// Round trip of every message type between two participants: every field,
// sequences included, arrives bit for bit.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <vector>

#include "test_util.hpp"

namespace formation::transport {
namespace {

using namespace std::chrono_literals;
using testing::BitEq;
using testing::Pattern;
using testing::TakeWithin;
using testing::TestDomain;

using testing::kTimeout;

class RoundTrip : public ::testing::Test {
 protected:
  dds::Participant pub_{TestDomain()};
  dds::Participant sub_{TestDomain()};

  // Writes `sample` from pub_ and checks that sub_ receives exactly one valid
  // sample, passed to `check`.
  template <class T, class F>
  void Exchange(const T& sample, F&& check) {
    auto wtopic = MakeTopic<T>(pub_);
    auto rtopic = MakeTopic<T>(sub_);
    const dds::Qos qos = TopicTraits<T>::DefaultQos();
    dds::Writer<T> writer(pub_, wtopic, qos);
    dds::Reader<T> reader(sub_, rtopic, qos);
    ASSERT_TRUE(writer.WaitForMatched(1, kTimeout));
    ASSERT_TRUE(reader.WaitForMatched(1, kTimeout));
    writer.Write(sample);
    std::size_t valid = 0;
    const std::size_t n =
        TakeWithin(sub_, reader, 1, kTimeout, [&](const T& got, const dds_sample_info_t& info) {
          ASSERT_TRUE(info.valid_data);
          EXPECT_EQ(info.instance_state, DDS_IST_ALIVE);
          ++valid;
          check(got);
        });
    EXPECT_EQ(n, 1u);
    EXPECT_EQ(valid, 1u);
  }
};

TEST_F(RoundTrip, WorldTickWithFullSequence) {
  std::vector<formation_msgs_RobotPose> poses(1024);  // the sequence bound
  for (std::size_t i = 0; i < poses.size(); ++i) {
    poses[i].robot_id = static_cast<int32_t>(i) - 3;
    poses[i].active = (i % 3) != 0;
    poses[i].x_m = Pattern(i, 0);
    poses[i].y_m = Pattern(i, 1);
    poses[i].theta_rad = Pattern(i, 2);
    poses[i].v_mps = Pattern(i, 3);
    poses[i].omega_radps = Pattern(i, 4);
  }
  formation_msgs_WorldTick tick{};
  tick.step = INT64_MIN + 7;
  tick.time_s = Pattern(7, 7);
  tick.robots._buffer = poses.data();
  tick.robots._length = tick.robots._maximum = static_cast<uint32_t>(poses.size());
  tick.robots._release = false;

  Exchange(tick, [&](const formation_msgs_WorldTick& got) {
    EXPECT_EQ(got.step, tick.step);
    EXPECT_TRUE(BitEq(got.time_s, tick.time_s));
    ASSERT_EQ(got.robots._length, poses.size());
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const auto& a = got.robots._buffer[i];
      const auto& b = poses[i];
      ASSERT_EQ(a.robot_id, b.robot_id) << i;
      ASSERT_EQ(a.active, b.active) << i;
      ASSERT_TRUE(BitEq(a.x_m, b.x_m)) << i;
      ASSERT_TRUE(BitEq(a.y_m, b.y_m)) << i;
      ASSERT_TRUE(BitEq(a.theta_rad, b.theta_rad)) << i;
      ASSERT_TRUE(BitEq(a.v_mps, b.v_mps)) << i;
      ASSERT_TRUE(BitEq(a.omega_radps, b.omega_radps)) << i;
    }
  });
}

TEST_F(RoundTrip, WorldTickWithEmptySequence) {
  formation_msgs_WorldTick tick{};
  tick.step = 42;
  tick.time_s = 0.42;
  Exchange(tick, [&](const formation_msgs_WorldTick& got) {
    EXPECT_EQ(got.step, 42);
    EXPECT_TRUE(BitEq(got.time_s, 0.42));
    EXPECT_EQ(got.robots._length, 0u);
  });
}

TEST_F(RoundTrip, RobotOutput) {
  formation_msgs_RobotOutput out{};
  out.robot_id = 17;
  out.step = INT64_MAX - 1;
  out.waypoint_index = -1;
  out.zone_phase = 255;
  out.mode = 3;
  double* reals[] = {&out.time_s,        &out.nav_x_m,    &out.nav_y_m,     &out.nav_vx_mps,
                     &out.nav_vy_mps,    &out.centre_x_m, &out.centre_y_m,  &out.centre_vx_mps,
                     &out.centre_vy_mps, &out.ref_x_m,    &out.ref_y_m,     &out.ref_theta_rad,
                     &out.rho_e_m,       &out.phi_e_rad,  &out.theta_e_rad, &out.tau_left_Nm,
                     &out.tau_right_Nm};
  for (std::size_t f = 0; f < std::size(reals); ++f) *reals[f] = Pattern(0, f);

  Exchange(out, [&](const formation_msgs_RobotOutput& got) {
    EXPECT_EQ(got.robot_id, 17);
    EXPECT_EQ(got.step, INT64_MAX - 1);
    EXPECT_EQ(got.waypoint_index, -1);
    EXPECT_EQ(got.zone_phase, 255);
    EXPECT_EQ(got.mode, 3);
    const double* got_reals[] = {&got.time_s,      &got.nav_x_m,       &got.nav_y_m,
                                 &got.nav_vx_mps,  &got.nav_vy_mps,    &got.centre_x_m,
                                 &got.centre_y_m,  &got.centre_vx_mps, &got.centre_vy_mps,
                                 &got.ref_x_m,     &got.ref_y_m,       &got.ref_theta_rad,
                                 &got.rho_e_m,     &got.phi_e_rad,     &got.theta_e_rad,
                                 &got.tau_left_Nm, &got.tau_right_Nm};
    for (std::size_t f = 0; f < std::size(reals); ++f) {
      EXPECT_TRUE(BitEq(*got_reals[f], *reals[f])) << "field " << f;
    }
  });
}

TEST_F(RoundTrip, ObstacleSetWithFullSequence) {
  std::vector<formation_msgs_Obstacle> obstacles(16);  // the sequence bound
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    auto& o = obstacles[i];
    o.id = static_cast<int32_t>(100 + i);
    o.shape = static_cast<uint8_t>(i % 2);
    o.centre_x_m = Pattern(i, 0);
    o.centre_y_m = Pattern(i, 1);
    o.half_x_m = Pattern(i, 2);
    o.half_y_m = Pattern(i, 3);
    o.radius_m = Pattern(i, 4);
    o.influence_m = Pattern(i, 5);
  }
  formation_msgs_ObstacleSet set{};
  set.obstacles._buffer = obstacles.data();
  set.obstacles._length = set.obstacles._maximum = static_cast<uint32_t>(obstacles.size());

  Exchange(set, [&](const formation_msgs_ObstacleSet& got) {
    ASSERT_EQ(got.obstacles._length, obstacles.size());
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      const auto& a = got.obstacles._buffer[i];
      const auto& b = obstacles[i];
      EXPECT_EQ(a.id, b.id);
      EXPECT_EQ(a.shape, b.shape);
      EXPECT_TRUE(BitEq(a.centre_x_m, b.centre_x_m));
      EXPECT_TRUE(BitEq(a.centre_y_m, b.centre_y_m));
      EXPECT_TRUE(BitEq(a.half_x_m, b.half_x_m));
      EXPECT_TRUE(BitEq(a.half_y_m, b.half_y_m));
      EXPECT_TRUE(BitEq(a.radius_m, b.radius_m));
      EXPECT_TRUE(BitEq(a.influence_m, b.influence_m));
    }
  });
}

TEST_F(RoundTrip, MissionWithFullSequence) {
  std::vector<formation_msgs_Waypoint> waypoints(256);  // the sequence bound
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    waypoints[i].x_m = Pattern(i, 0);
    waypoints[i].y_m = Pattern(i, 1);
  }
  formation_msgs_Mission m{};
  m.valid_from_step = 1234567890123;
  m.law_kind = 3;
  double* reals[] = {&m.alpha_m,     &m.k_sk,
                     &m.k_r,         &m.force_x_N,
                     &m.force_y_N,   &m.amplitude_N,
                     &m.length_m,    &m.waypoint_gain_Npm,
                     &m.max_force_N, &m.waypoint_tolerance_m,
                     &m.centre_x0_m, &m.centre_y0_m};
  for (std::size_t f = 0; f < std::size(reals); ++f) *reals[f] = Pattern(3, f);
  m.waypoints._buffer = waypoints.data();
  m.waypoints._length = m.waypoints._maximum = static_cast<uint32_t>(waypoints.size());

  Exchange(m, [&](const formation_msgs_Mission& got) {
    EXPECT_EQ(got.valid_from_step, m.valid_from_step);
    EXPECT_EQ(got.law_kind, 3);
    const double* got_reals[] = {&got.alpha_m,     &got.k_sk,
                                 &got.k_r,         &got.force_x_N,
                                 &got.force_y_N,   &got.amplitude_N,
                                 &got.length_m,    &got.waypoint_gain_Npm,
                                 &got.max_force_N, &got.waypoint_tolerance_m,
                                 &got.centre_x0_m, &got.centre_y0_m};
    for (std::size_t f = 0; f < std::size(reals); ++f) {
      EXPECT_TRUE(BitEq(*got_reals[f], *reals[f])) << "field " << f;
    }
    ASSERT_EQ(got.waypoints._length, waypoints.size());
    for (std::size_t i = 0; i < waypoints.size(); ++i) {
      EXPECT_TRUE(BitEq(got.waypoints._buffer[i].x_m, waypoints[i].x_m)) << i;
      EXPECT_TRUE(BitEq(got.waypoints._buffer[i].y_m, waypoints[i].y_m)) << i;
    }
  });
}

TEST_F(RoundTrip, Ready) {
  formation_msgs_Ready r{};
  const std::string node(64, 'n');  // the string bound
  std::memcpy(r.node, node.data(), node.size());
  std::strcpy(r.role, "robot");
  r.robot_id = 3;
  r.pid = 123456;
  Exchange(r, [&](const formation_msgs_Ready& got) {
    EXPECT_EQ(std::string(got.node), node);
    EXPECT_STREQ(got.role, "robot");
    EXPECT_EQ(got.robot_id, 3);
    EXPECT_EQ(got.pid, 123456);
  });
}

// Writing more elements than the IDL bound is refused by the serializer.
TEST_F(RoundTrip, OversizeSequenceIsRejected) {
  std::vector<formation_msgs_Obstacle> obstacles(17);
  formation_msgs_ObstacleSet set{};
  set.obstacles._buffer = obstacles.data();
  set.obstacles._length = set.obstacles._maximum = 17;
  auto topic = MakeTopic<formation_msgs_ObstacleSet>(pub_);
  dds::Writer<formation_msgs_ObstacleSet> writer(pub_, topic, qos::ObstacleSet());
  EXPECT_THROW(writer.Write(set), dds::DdsError);
}

// The preallocated sample buffer is reused: the second take of a same-sized
// sequence lands in the buffer Cyclone allocated for the first one.
TEST_F(RoundTrip, TakeReusesSequenceBuffers) {
  std::vector<formation_msgs_RobotPose> poses(64);
  formation_msgs_WorldTick tick{};
  tick.robots._buffer = poses.data();
  tick.robots._length = tick.robots._maximum = static_cast<uint32_t>(poses.size());

  auto wtopic = MakeTopic<formation_msgs_WorldTick>(pub_);
  auto rtopic = MakeTopic<formation_msgs_WorldTick>(sub_);
  dds::Writer<formation_msgs_WorldTick> writer(pub_, wtopic, qos::WorldTick());
  dds::Reader<formation_msgs_WorldTick> reader(sub_, rtopic, qos::WorldTick());
  ASSERT_TRUE(writer.WaitForMatched(1, kTimeout));

  std::vector<const void*> buffers;
  std::vector<const void*> samples;
  for (int64_t step = 0; step < 3; ++step) {
    tick.step = step;
    writer.Write(tick);
    ASSERT_EQ(TakeWithin(sub_, reader, 1, kTimeout,
                         [&](const formation_msgs_WorldTick& got, const dds_sample_info_t&) {
                           EXPECT_EQ(got.step, step);
                           samples.push_back(&got);
                           buffers.push_back(got.robots._buffer);
                         }),
              1u);
  }
  ASSERT_EQ(buffers.size(), 3u);
  EXPECT_EQ(samples[0], samples[1]);
  EXPECT_EQ(samples[1], samples[2]);
  EXPECT_EQ(buffers[0], buffers[1]);
  EXPECT_EQ(buffers[1], buffers[2]);
}

}  // namespace
}  // namespace formation::transport
