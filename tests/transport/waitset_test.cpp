// WaitSet with guard and read conditions.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <thread>

#include "test_util.hpp"

namespace formation::transport {
namespace {

using namespace std::chrono_literals;
using testing::TestDomain;

constexpr dds_attach_t kGuard = 7;
constexpr dds_attach_t kData = 8;

// The clean-shutdown pattern: a thread blocked forever in Wait is woken by a
// guard condition set from another thread.
TEST(WaitSet, WakesOnGuardCondition) {
  dds::Participant p(TestDomain());
  dds::GuardCondition stop(p);
  dds::WaitSet waitset(p);
  waitset.Attach(stop, kGuard);

  std::array<dds_attach_t, 2> triggered{};
  std::size_t n = 0;
  std::chrono::steady_clock::duration waited{};
  std::thread waiter([&] {
    const auto start = std::chrono::steady_clock::now();
    n = waitset.Wait(triggered, dds::kInfinite);
    waited = std::chrono::steady_clock::now() - start;
  });
  std::this_thread::sleep_for(50ms);
  EXPECT_FALSE(stop.Read());
  stop.Set();
  waiter.join();
  ASSERT_EQ(n, 1u);
  EXPECT_EQ(triggered[0], kGuard);
  EXPECT_GE(waited, 40ms);
  EXPECT_LT(waited, 2s);
  EXPECT_TRUE(stop.Take());  // reads and resets
  EXPECT_FALSE(stop.Read());
  EXPECT_FALSE(waitset.Wait(10ms));  // not triggered any more
}

TEST(WaitSet, WakesOnReadConditionAndTimesOut) {
  dds::Participant p(TestDomain());
  auto topic = MakeTopic<formation_msgs_WorldTick>(p);
  dds::Writer<formation_msgs_WorldTick> writer(p, topic, qos::WorldTick());
  dds::Reader<formation_msgs_WorldTick> reader(p, topic, qos::WorldTick());
  dds::ReadCondition data(reader);
  dds::GuardCondition stop(p);
  dds::WaitSet waitset(p);
  waitset.Attach(data, kData);
  waitset.Attach(stop, kGuard);
  ASSERT_TRUE(writer.WaitForMatched(1, 2s));

  std::array<dds_attach_t, 2> triggered{};
  EXPECT_EQ(waitset.Wait(triggered, 20ms), 0u);  // timeout

  formation_msgs_WorldTick tick{};
  tick.step = 9;
  writer.Write(tick);
  ASSERT_EQ(waitset.Wait(triggered, 2s), 1u);
  EXPECT_EQ(triggered[0], kData);
  int64_t step = -1;
  EXPECT_EQ(reader.Take(data, [&](const formation_msgs_WorldTick& s,
                                  const dds_sample_info_t&) { step = s.step; }),
            1u);
  EXPECT_EQ(step, 9);
  EXPECT_EQ(waitset.Wait(triggered, 10ms), 0u);  // taken: no longer triggered

  waitset.Detach(data);
  writer.Write(tick);
  EXPECT_EQ(waitset.Wait(triggered, 20ms), 0u);  // detached
}

TEST(WaitSet, TakeFromOwnCallbackIsRefused) {
  dds::Participant p(TestDomain());
  auto topic = MakeTopic<formation_msgs_WorldTick>(p);
  dds::Writer<formation_msgs_WorldTick> writer(p, topic, qos::WorldTick());
  dds::Reader<formation_msgs_WorldTick> reader(p, topic, qos::WorldTick());
  ASSERT_TRUE(writer.WaitForMatched(1, 2s));
  writer.Write(formation_msgs_WorldTick{});
  auto nested = [&](const formation_msgs_WorldTick&, const dds_sample_info_t&) {
    reader.Take([](const formation_msgs_WorldTick&, const dds_sample_info_t&) {});
  };
  EXPECT_THROW(reader.Take(nested), std::logic_error);
  // The reader is usable again afterwards.
  writer.Write(formation_msgs_WorldTick{});
  EXPECT_EQ(reader.Take([](const formation_msgs_WorldTick&, const dds_sample_info_t&) {}), 1u);
}

}  // namespace
}  // namespace formation::transport
