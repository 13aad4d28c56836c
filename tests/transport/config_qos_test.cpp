// The loopback configuration and the QoS profiles.
#include <gtest/gtest.h>

#include <cstdlib>
#include <optional>
#include <string>

#include "test_util.hpp"

namespace formation::transport {
namespace {

using namespace std::chrono_literals;
using testing::TestDomain;

using testing::Contains;

// Sets an environment variable for the scope and restores the old value.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (old_) {
      setenv(name_, old_->c_str(), 1);
    } else {
      unsetenv(name_);
    }
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(LoopbackConfig, ContainsTheLoopbackSettings) {
  const std::string xml = dds::LoopbackConfigXml(40);
  EXPECT_TRUE(Contains(xml, "<NetworkInterface name=\"lo\"/>"));
  EXPECT_TRUE(Contains(xml, "<AllowMulticast>false</AllowMulticast>"));
  EXPECT_TRUE(Contains(xml, "<ParticipantIndex>auto</ParticipantIndex>"));
  EXPECT_TRUE(Contains(xml, "<MaxAutoParticipantIndex>39</MaxAutoParticipantIndex>"));
  EXPECT_TRUE(Contains(xml, "<Peer Address=\"127.0.0.1\"/>"));
  EXPECT_TRUE(Contains(xml, "<EnableTopicDiscoveryEndpoints>true</EnableTopicDiscoveryEndpoints>"));
  EXPECT_THROW(dds::LoopbackConfigXml(0), std::invalid_argument);
  EXPECT_THROW(dds::LoopbackConfigXml(dds::kMaxLoopbackParticipants + 1), std::invalid_argument);
  EXPECT_NO_THROW(dds::LoopbackConfigXml(dds::kMaxLoopbackParticipants));
}

TEST(LoopbackConfig, DoesNotOverrideTheUser) {
  {
    ScopedEnv env("CYCLONEDDS_URI", "file:///somewhere/else.xml");
    EXPECT_FALSE(dds::ConfigureLoopbackIfUnset(10));
    EXPECT_STREQ(std::getenv("CYCLONEDDS_URI"), "file:///somewhere/else.xml");
  }
  {
    ScopedEnv env("CYCLONEDDS_URI", "");
    EXPECT_TRUE(dds::ConfigureLoopbackIfUnset(10));
    EXPECT_EQ(std::string(std::getenv("CYCLONEDDS_URI")), dds::LoopbackConfigXml(10));
  }
}

// Cyclone rejects unknown elements, so creating a participant validates the
// XML. Another domain id: the configuration is read when a domain is created.
TEST(LoopbackConfig, InlineAndFileConfigsAreAcceptedByCyclone) {
  {
    ScopedEnv env("CYCLONEDDS_URI", dds::LoopbackConfigXml(120));
    EXPECT_NO_THROW(dds::Participant(TestDomain() + 1));
  }
  {
    ScopedEnv env("CYCLONEDDS_URI", std::string("file://") + FORMATION_LOOPBACK_XML);
    EXPECT_NO_THROW(dds::Participant(TestDomain() + 1));
  }
  {
    ScopedEnv env("CYCLONEDDS_URI", "<CycloneDDS><Domain><NoSuchElement/></Domain></CycloneDDS>");
    EXPECT_THROW(dds::Participant(TestDomain() + 1), dds::DdsError);
  }
}

struct Expected {
  const char* name;
  dds::Qos qos;
  dds_durability_kind_t durability;
  int32_t depth;
  dds_duration_t lease;
};

TEST(QosProfiles, MatchTheDocumentedTable) {
  const Expected table[] = {
      {"world_tick", qos::WorldTick(), DDS_DURABILITY_VOLATILE, 32, DDS_SECS(1)},
      {"robot_output", qos::RobotOutput(), DDS_DURABILITY_VOLATILE, 32, DDS_SECS(1)},
      {"obstacles", qos::ObstacleSet(), DDS_DURABILITY_TRANSIENT_LOCAL, 1, DDS_INFINITY},
      {"mission", qos::Mission(), DDS_DURABILITY_TRANSIENT_LOCAL, 1, DDS_INFINITY},
      {"ready", qos::Ready(), DDS_DURABILITY_TRANSIENT_LOCAL, 1, DDS_INFINITY},
  };
  for (const Expected& e : table) {
    SCOPED_TRACE(e.name);
    dds_reliability_kind_t reliability{};
    dds_duration_t blocking = 0;
    ASSERT_TRUE(dds_qget_reliability(e.qos.get(), &reliability, &blocking));
    EXPECT_EQ(reliability, DDS_RELIABILITY_RELIABLE);
    dds_durability_kind_t durability{};
    ASSERT_TRUE(dds_qget_durability(e.qos.get(), &durability));
    EXPECT_EQ(durability, e.durability);
    dds_history_kind_t history{};
    int32_t depth = 0;
    ASSERT_TRUE(dds_qget_history(e.qos.get(), &history, &depth));
    EXPECT_EQ(history, DDS_HISTORY_KEEP_LAST);
    EXPECT_EQ(depth, e.depth);
    dds_liveliness_kind_t liveliness{};
    dds_duration_t lease = 0;
    ASSERT_TRUE(dds_qget_liveliness(e.qos.get(), &liveliness, &lease));
    EXPECT_EQ(liveliness, DDS_LIVELINESS_AUTOMATIC);
    EXPECT_EQ(lease, e.lease);
    dds_duration_t deadline = 0;
    ASSERT_TRUE(dds_qget_deadline(e.qos.get(), &deadline));
    EXPECT_EQ(deadline, DDS_INFINITY);
  }
  dds_duration_t lease = 0, deadline = 0;
  dds_liveliness_kind_t kind{};
  const dds::Qos custom = qos::RobotOutput(300ms, 50ms);
  ASSERT_TRUE(dds_qget_liveliness(custom.get(), &kind, &lease));
  ASSERT_TRUE(dds_qget_deadline(custom.get(), &deadline));
  EXPECT_EQ(lease, DDS_MSECS(300));
  EXPECT_EQ(deadline, DDS_MSECS(50));
}

TEST(QosProfiles, CopyAndMove) {
  dds::Qos a = qos::Ready();
  dds::Qos b = a;  // deep copy
  dds_qset_durability(a.get(), DDS_DURABILITY_VOLATILE);
  dds_durability_kind_t kind{};
  ASSERT_TRUE(dds_qget_durability(b.get(), &kind));
  EXPECT_EQ(kind, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds::Qos c = std::move(b);
  ASSERT_TRUE(dds_qget_durability(c.get(), &kind));
  EXPECT_EQ(kind, DDS_DURABILITY_TRANSIENT_LOCAL);
  EXPECT_EQ(dds::ToDdsDuration(dds::kInfinite), DDS_INFINITY);
  EXPECT_EQ(dds::ToDdsDuration(-1s), 0);
  EXPECT_EQ(dds::ToDdsDuration(250ms), DDS_MSECS(250));
}

}  // namespace
}  // namespace formation::transport
