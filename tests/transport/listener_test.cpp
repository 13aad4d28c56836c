// DataListener (samples handled on Cyclone's receive thread), ReentryGuard,
// and the output reader profile that ignores its own participant's writer.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "test_util.hpp"

namespace formation::transport {
namespace {

using namespace std::chrono_literals;
using testing::TestDomain;

formation_msgs_RobotOutput Output(int32_t robot_id, int64_t step) {
  formation_msgs_RobotOutput out{};
  out.robot_id = robot_id;
  out.step = step;
  return out;
}

// Every sample of another participant's writer reaches the listener, in
// order. Both participants are in this process, so Cyclone delivers
// locally, inside dds_write, on the writer's thread (across processes it is
// the receive thread): the reason a listener must never lock what a
// write from its own process may already hold (listener.hpp).
TEST(DataListener, DeliversEverySampleInOrder) {
  dds::Participant pub(TestDomain()), sub(TestDomain());
  auto wtopic = MakeTopic<formation_msgs_RobotOutput>(pub, qos::RobotOutput());
  auto rtopic = MakeTopic<formation_msgs_RobotOutput>(sub, qos::RobotOutput());
  dds::Writer<formation_msgs_RobotOutput> writer(pub, wtopic, qos::RobotOutput());
  dds::Reader<formation_msgs_RobotOutput> reader(sub, rtopic, qos::RobotOutputReader());
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<int64_t> steps;
  std::vector<std::thread::id> threads;
  dds::DataListener listener(reader.Handle(), [&] {
    const std::lock_guard<std::mutex> lock(mutex);
    reader.Take([&](const formation_msgs_RobotOutput& o, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      steps.push_back(o.step);
      threads.push_back(std::this_thread::get_id());
    });
    cv.notify_all();
  });
  ASSERT_TRUE(writer.WaitForMatched(1, 5s));
  ASSERT_TRUE(reader.WaitForMatched(1, 5s));
  constexpr int kSamples = 50;
  for (int k = 0; k < kSamples; ++k) {
    writer.Write(Output(3, k));
    std::this_thread::sleep_for(1ms);  // keep-last 8 per instance: do not outrun the reader
  }
  std::unique_lock<std::mutex> lock(mutex);
  ASSERT_TRUE(cv.wait_for(lock, 5s, [&] { return steps.size() >= kSamples; }))
      << "received " << steps.size() << " of " << kSamples;
  for (int k = 0; k < kSamples; ++k) EXPECT_EQ(steps[static_cast<size_t>(k)], k);
  for (const auto& id : threads) EXPECT_EQ(id, std::this_thread::get_id());  // local delivery
  EXPECT_EQ(listener.TakeError(), nullptr);
}

// An exception thrown by on_data cannot go into Cyclone's C code: it is kept
// for the node's thread, once.
TEST(DataListener, KeepsTheFirstExceptionForTheNodesThread) {
  dds::Participant pub(TestDomain()), sub(TestDomain());
  auto wtopic = MakeTopic<formation_msgs_RobotOutput>(pub, qos::RobotOutput());
  auto rtopic = MakeTopic<formation_msgs_RobotOutput>(sub, qos::RobotOutput());
  dds::Writer<formation_msgs_RobotOutput> writer(pub, wtopic, qos::RobotOutput());
  dds::Reader<formation_msgs_RobotOutput> reader(sub, rtopic, qos::RobotOutputReader());
  std::atomic<int> calls{0};
  dds::DataListener listener(reader.Handle(), [&] {
    reader.Take([](const formation_msgs_RobotOutput&, const dds_sample_info_t&) {});
    throw std::runtime_error("bad sample " + std::to_string(++calls));
  });
  ASSERT_TRUE(writer.WaitForMatched(1, 5s));
  writer.Write(Output(1, 0));
  const auto give_up = std::chrono::steady_clock::now() + 5s;
  while (calls.load() == 0 && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_GT(calls.load(), 0);
  const std::exception_ptr error = listener.TakeError();
  ASSERT_NE(error, nullptr);
  try {
    std::rethrow_exception(error);
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "bad sample 1");
  }
  EXPECT_EQ(listener.TakeError(), nullptr);  // handed over once
}

// qos::RobotOutputReader ignores the writers of its own participant: a
// robot never reads its own output, and its write never runs its own
// listener inside dds_write (Cyclone deadlocks on that re-entry).
TEST(DataListener, OutputReaderIgnoresItsOwnParticipant) {
  dds::Participant robot(TestDomain()), peer(TestDomain());
  auto topic = MakeTopic<formation_msgs_RobotOutput>(robot, qos::RobotOutput());
  auto peer_topic = MakeTopic<formation_msgs_RobotOutput>(peer, qos::RobotOutput());
  dds::Writer<formation_msgs_RobotOutput> own_writer(robot, topic, qos::RobotOutput());
  dds::Reader<formation_msgs_RobotOutput> reader(robot, topic, qos::RobotOutputReader());
  dds::Writer<formation_msgs_RobotOutput> peer_writer(peer, peer_topic, qos::RobotOutput());
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<int32_t> ids;
  dds::DataListener listener(reader.Handle(), [&] {
    const std::lock_guard<std::mutex> lock(mutex);  // would deadlock if run inside own_writer.Write
    reader.Take([&](const formation_msgs_RobotOutput& o, const dds_sample_info_t& info) {
      if (info.valid_data) ids.push_back(o.robot_id);
    });
    cv.notify_all();
  });
  ASSERT_TRUE(reader.WaitForMatched(1, 5s));  // the peer's writer
  EXPECT_EQ(own_writer.MatchedCount(), 0u);   // nobody else reads outputs here
  {
    const std::lock_guard<std::mutex> lock(mutex);
    own_writer.Write(Output(1, 0));  // not delivered here: no re-entry under the lock
  }
  peer_writer.Write(Output(2, 0));
  std::unique_lock<std::mutex> lock(mutex);
  ASSERT_TRUE(cv.wait_for(lock, 5s, [&] { return !ids.empty(); }));
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(ids, std::vector<int32_t>{2});
  EXPECT_EQ(reader.MatchedCount(), 1u);  // the peer's writer only
}

// The liveliness callback is called once per change, naming the writer that
// changed: a writer that lapsed is told apart from one that came back alive
// since (a status read later holds only the last changed writer). Changes
// from before the listener was installed are in the status: the world reads
// (and so resets) it before installing its listener, as here.
TEST(DataListener, ReportsEachLivelinessChangeWithItsWriter) {
  dds::Participant pub(TestDomain()), sub(TestDomain());
  dds::Qos manual = qos::RobotOutput();
  dds_qset_liveliness(manual.get(), DDS_LIVELINESS_MANUAL_BY_TOPIC, DDS_MSECS(300));
  auto wtopic = MakeTopic<formation_msgs_RobotOutput>(pub, qos::RobotOutput());
  auto rtopic = MakeTopic<formation_msgs_RobotOutput>(sub, qos::RobotOutput());
  dds::Writer<formation_msgs_RobotOutput> a(pub, wtopic, manual), b(pub, wtopic, manual);
  dds::Reader<formation_msgs_RobotOutput> reader(sub, rtopic, qos::RobotOutputReader());
  const auto wait_for = [&](auto pred) {
    const auto give_up = std::chrono::steady_clock::now() + 5s;
    while (!pred() && std::chrono::steady_clock::now() < give_up) std::this_thread::sleep_for(5ms);
    return pred();
  };
  ASSERT_TRUE(reader.WaitForMatched(2, 5s));
  a.Write(Output(1, 0));
  b.Write(Output(2, 0));
  std::map<int32_t, dds_instance_handle_t> writer_of_id;
  ASSERT_TRUE(wait_for([&] {
    reader.Take([&](const formation_msgs_RobotOutput& o, const dds_sample_info_t& info) {
      if (info.valid_data) writer_of_id[o.robot_id] = info.publication_handle;
    });
    return writer_of_id.size() == 2;
  }));
  const dds_instance_handle_t wa = writer_of_id[1], wb = writer_of_id[2];

  struct Change {
    dds_instance_handle_t writer;
    int32_t alive_change, not_alive_change;
  };
  std::mutex mutex;
  std::vector<Change> changes;
  const auto count = [&](dds_instance_handle_t w, bool lapse) {
    const std::lock_guard<std::mutex> lock(mutex);
    return std::count_if(changes.begin(), changes.end(), [&](const Change& c) {
      return c.writer == w && (lapse ? c.alive_change < 0 : c.alive_change > 0);
    });
  };
  (void)reader.Liveliness();  // resets the change counts of the matching
  dds::DataListener listener(reader.Handle(), {}, [&](const dds_liveliness_changed_status_t& s) {
    const std::lock_guard<std::mutex> lock(mutex);
    changes.push_back({s.last_publication_handle, s.alive_count_change, s.not_alive_count_change});
  });
  // a lapses while b keeps writing; then b lapses and comes back.
  for (int i = 0; i < 30; ++i) {
    b.Write(Output(2, i + 1));
    std::this_thread::sleep_for(25ms);
  }
  ASSERT_TRUE(wait_for([&] { return count(wa, true) == 1; })) << "a's lapse not reported";
  EXPECT_EQ(count(wb, true), 0) << "b wrote within its lease all along";
  ASSERT_TRUE(wait_for([&] { return count(wb, true) == 1; })) << "b's lapse not reported";
  b.Write(Output(2, 100));
  ASSERT_TRUE(wait_for([&] { return count(wb, false) == 1; })) << "b's return not reported";
  const std::lock_guard<std::mutex> lock(mutex);
  ASSERT_EQ(changes.size(), 3u);
  for (const Change& c : changes) {
    // One writer per call: one moves from alive to not alive or back.
    EXPECT_EQ(std::abs(c.alive_change), 1);
    EXPECT_EQ(c.not_alive_change, -c.alive_change);
  }
}

TEST(ReentryGuard, TellsANestedEntryOnTheSameThread) {
  const dds::ReentryGuard outer;
  EXPECT_TRUE(outer.entered());
  {
    const dds::ReentryGuard inner;
    EXPECT_FALSE(inner.entered());
  }
  bool other_thread = false;
  std::thread([&] { other_thread = dds::ReentryGuard().entered(); }).join();
  EXPECT_TRUE(other_thread);  // one flag per thread
}

TEST(ReentryGuard, IsFreeAgainAfterTheOuterSection) {
  { const dds::ReentryGuard first; }
  const dds::ReentryGuard second;
  EXPECT_TRUE(second.entered());
}

}  // namespace
}  // namespace formation::transport
