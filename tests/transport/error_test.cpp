// DdsError carries the return code and dds_strretcode text.
#include <gtest/gtest.h>

#include <string>

#include "test_util.hpp"

namespace formation::transport {
namespace {

using testing::TestDomain;

using testing::Contains;

TEST(DdsError, InvalidTopicNameMessageHasRetcodeText) {
  dds::Participant p(TestDomain());
  try {
    dds::Topic<formation_msgs_WorldTick> topic(p, "bad name with spaces*",
                                               formation_msgs_WorldTick_desc, qos::WorldTick());
    FAIL() << "dds_create_topic accepted an invalid name";
  } catch (const dds::DdsError& e) {
    EXPECT_EQ(e.code(), DDS_RETCODE_BAD_PARAMETER);
    const std::string what = e.what();
    EXPECT_TRUE(Contains(what, dds_strretcode(e.code()))) << what;
    EXPECT_TRUE(Contains(what, "dds_create_topic 'bad name with spaces*'")) << what;
    EXPECT_EQ(what, std::string("dds_create_topic 'bad name with spaces*': ") +
                        dds_strretcode(DDS_RETCODE_BAD_PARAMETER));
  }
}

TEST(DdsError, DeletedEntity) {
  dds::Participant p(TestDomain());
  auto topic = MakeTopic<formation_msgs_RobotOutput>(p);
  dds::Reader<formation_msgs_RobotOutput> reader(p, topic, qos::RobotOutput());
  p.Delete();
  try {
    reader.Take([](const formation_msgs_RobotOutput&, const dds_sample_info_t&) {});
    FAIL() << "dds_take on a deleted reader succeeded";
  } catch (const dds::DdsError& e) {
    EXPECT_LT(e.code(), 0);
    const std::string what = e.what();
    EXPECT_TRUE(Contains(what, dds_strretcode(e.code()))) << what;
    EXPECT_TRUE(Contains(what, "dds_take 'formation/robot_output'")) << what;
  }
}

TEST(DdsError, CheckPassesNonNegativeValuesThrough) {
  EXPECT_EQ(dds::Check(0, "x"), 0);
  EXPECT_EQ(dds::Check(17, "x"), 17);
  try {
    dds::Check(DDS_RETCODE_TIMEOUT, "waiting for godot");
    FAIL();
  } catch (const dds::DdsError& e) {
    EXPECT_EQ(e.code(), DDS_RETCODE_TIMEOUT);
    EXPECT_EQ(std::string(e.what()),
              std::string("waiting for godot: ") + dds_strretcode(DDS_RETCODE_TIMEOUT));
  }
}

TEST(DdsError, DescriptorOfAnotherTypeIsRefused) {
  dds::Participant p(TestDomain());
  EXPECT_THROW((dds::Topic<formation_msgs_WorldTick>(p, "formation/x", formation_msgs_Ready_desc,
                                                     qos::Ready())),
               std::invalid_argument);
}

}  // namespace
}  // namespace formation::transport
