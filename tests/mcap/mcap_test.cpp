// formation_spy's MCAP writer and reader (tools/formation_spy/mcap_*.hpp):
// what is written reads back the same; every truncation and every changed
// byte of a file is rejected with a SpyError (never a crash or a silently
// different result); recordings survive recording -> MCAP -> recording.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "codec.hpp"
#include "common.hpp"
#include "mcap_format.hpp"
#include "mcap_reader.hpp"
#include "mcap_recording.hpp"
#include "mcap_writer.hpp"
#include "recording.hpp"
#include "schema.hpp"

namespace formation::spy {
namespace {
namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("formation_mcap_test." + std::to_string(getpid()) + "." +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A small file: two schemas, three channels (one without messages), 40
/// messages over several chunks (chunk size 200 bytes), one metadata record.
fs::path WriteSample(const fs::path& dir) {
  const fs::path p = dir / "sample.mcap";
  mcap::Writer w(p, "test", /*chunk_bytes=*/200);
  const uint16_t s1 = w.AddSchema("A", "jsonschema", R"({"type":"object"})");
  const uint16_t s2 = w.AddSchema("B", "jsonschema", R"({"type":"object","required":["x"]})");
  const uint16_t a = w.AddChannel(s1, "topic/a", "json", {{"k", "v"}});
  const uint16_t b = w.AddChannel(s2, "topic/b", "json");
  w.AddChannel(s2, "topic/empty", "json");
  for (uint32_t i = 0; i < 40; ++i) {
    const std::string data = "{\"x\":" + std::to_string(i) + "}";
    w.WriteMessage(i % 3 == 0 ? b : a, i, 1000 + 10 * i, 5 * i, data);
  }
  w.AddMetadata("meta", {{"one", "1"}, {"two", "\"2\""}});
  w.Finish();
  return p;
}

TEST(Mcap, WhatIsWrittenReadsBack) {
  TempDir tmp;
  const mcap::File f = mcap::Read(WriteSample(tmp.path()));
  EXPECT_EQ(f.library, "test");
  ASSERT_EQ(f.schemas.size(), 2u);
  EXPECT_EQ(f.schemas.at(2).data, R"({"type":"object","required":["x"]})");
  ASSERT_EQ(f.channels.size(), 3u);
  EXPECT_EQ(f.channels.at(0).topic, "topic/a");
  EXPECT_EQ(f.channels.at(0).metadata.at("k"), "v");
  EXPECT_EQ(f.channels.at(1).schema_id, 2);
  EXPECT_EQ(f.channels.at(2).topic, "topic/empty");
  ASSERT_EQ(f.messages.size(), 40u);
  for (uint32_t i = 0; i < 40; ++i) {
    const mcap::Message& m = f.messages[i];
    EXPECT_EQ(m.channel, i % 3 == 0 ? 1 : 0);
    EXPECT_EQ(m.sequence, i);
    EXPECT_EQ(m.log_time_ns, 1000 + 10 * i);
    EXPECT_EQ(m.publish_time_ns, 5 * i);
    EXPECT_EQ(m.data, "{\"x\":" + std::to_string(i) + "}");
  }
  ASSERT_EQ(f.metadata.size(), 1u);
  EXPECT_EQ(f.metadata[0].entries.at("two"), "\"2\"");
  EXPECT_TRUE(f.has_summary);
  EXPECT_TRUE(f.has_statistics);  // and checked against the 40 messages
}

TEST(Mcap, EmptyFileIsValid) {
  TempDir tmp;
  const fs::path p = tmp.path() / "empty.mcap";
  mcap::Writer(p, "test").Finish();
  const mcap::File f = mcap::Read(p);
  EXPECT_TRUE(f.messages.empty());
  EXPECT_TRUE(f.channels.empty());
}

TEST(Mcap, StartsAndEndsWithTheMagic) {
  TempDir tmp;
  const std::string bytes = Slurp(WriteSample(tmp.path()));
  ASSERT_GT(bytes.size(), 16u);
  EXPECT_EQ(bytes.substr(0, 8), std::string(mcap::kMagic));
  EXPECT_EQ(bytes.substr(bytes.size() - 8), std::string(mcap::kMagic));
  EXPECT_EQ(static_cast<uint8_t>(bytes[8]), mcap::kHeader);
  // The footer: opcode, length 20, then summary_start (inside the file).
  const std::size_t footer = bytes.size() - 8 - 29;
  EXPECT_EQ(static_cast<uint8_t>(bytes[footer]), mcap::kFooter);
  uint64_t summary_start = 0;
  std::memcpy(&summary_start, bytes.data() + footer + 9, 8);  // little-endian host
  EXPECT_GT(summary_start, 8u);
  EXPECT_LT(summary_start, footer);
}

void ExpectRejected(const std::string& bytes, const std::string& what) {
  try {
    mcap::Parse(bytes, "f");
    ADD_FAILURE() << what << ": accepted";
  } catch (const SpyError& e) {
    EXPECT_EQ(e.code(), kFailure) << what;
    const std::string msg = e.what();
    EXPECT_TRUE(msg.find("truncated") != std::string::npos ||
                msg.find("corrupt") != std::string::npos ||
                msg.find("not an MCAP file") != std::string::npos)
        << what << ": " << msg;
  }
}

TEST(Mcap, EveryTruncationIsRejected) {
  TempDir tmp;
  const std::string bytes = Slurp(WriteSample(tmp.path()));
  for (std::size_t n = 0; n < bytes.size(); ++n)
    ExpectRejected(bytes.substr(0, n), "first " + std::to_string(n) + " bytes");
  ExpectRejected(bytes + "x", "a byte appended");
}

TEST(Mcap, EveryChangedByteIsRejected) {
  // The data section CRC covers everything before DataEnd, the summary CRC
  // the rest up to the footer's own CRC field, which must match; the
  // closing magic is checked.
  TempDir tmp;
  const std::string bytes = Slurp(WriteSample(tmp.path()));
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (const unsigned char flip : {0x01, 0x80}) {
      std::string b = bytes;
      b[i] = static_cast<char>(static_cast<unsigned char>(b[i]) ^ flip);
      ExpectRejected(b, "byte " + std::to_string(i) + " ^ " + std::to_string(flip));
    }
  }
}

TEST(Mcap, TruncatedFileSaysTruncated) {
  TempDir tmp;
  const std::string bytes = Slurp(WriteSample(tmp.path()));
  try {
    mcap::Parse(bytes.substr(0, bytes.size() / 2), "half.mcap");
    FAIL() << "accepted half a file";
  } catch (const SpyError& e) {
    EXPECT_NE(std::string(e.what()).find("half.mcap: truncated MCAP"), std::string::npos)
        << e.what();
  }
}

TEST(Mcap, GarbageIsNotAnMcapFile) {
  ExpectRejected("", "empty");
  ExpectRejected("hello, world, this is not MCAP", "text");
  TempDir tmp;
  const fs::path p = tmp.path() / "text.mcap";
  std::ofstream(p) << "{\"t_s\": 0}\n";
  EXPECT_FALSE(mcap::HasMagic(p));
  EXPECT_THROW(RecordingReader r(p), SpyError);
}

// ---- recordings ----------------------------------------------------------------

LoadedRecording SampleRecording() {
  LoadedRecording rec;
  rec.index = Json{{"format", kRecordingFormat},
                   {"version", kRecordingVersion},
                   {"start_time_ns", 1'700'000'000'000'000'000LL},
                   {"domain", 7},
                   {"topics", Json::array({{{"name", "formation/world_tick"}},
                                           {{"name", "formation/robot_output"}},
                                           {{"name", "formation/ready"}}})}};
  formation_msgs_RobotPose poses[2] = {
      {1, true, 0.5, -0.25, 3.0, 0.1, -0.1},
      {2, true, std::numeric_limits<double>::quiet_NaN(), 1, 2, 3, 4}};
  for (int k = 0; k < 30; ++k) {
    formation_msgs_WorldTick t{};
    t.step = k;
    t.time_s = k * 0.01;
    t.robots._length = t.robots._maximum = 2;
    t.robots._buffer = poses;
    RecordedSample s;
    s.t_s = 0.5 + k * 0.001;
    s.data = ToJson(t);
    rec.topics["formation/world_tick"].push_back(s);
    for (int r = 1; r <= 2; ++r) {
      formation_msgs_RobotOutput o{};
      o.robot_id = r;
      o.step = k;
      o.time_s = k * 0.01;
      o.nav_x_m = 1.0 / 3.0 + k;
      RecordedSample so;
      so.t_s = s.t_s + 0.0001 * r;
      so.data = ToJson(o);
      rec.topics["formation/robot_output"].push_back(so);
    }
  }
  RecordedSample gone;
  gone.t_s = 0.9;
  gone.valid = false;
  gone.instance_state = "no_writers";
  gone.source_timestamp_ns = 1234;
  gone.data = Json{{"robot_id", 2}};
  rec.topics["formation/robot_output"].push_back(gone);
  rec.topics["formation/ready"];  // recorded, no samples
  return rec;
}

TEST(McapRecording, RoundTripKeepsSamplesOrderAndStateChanges) {
  TempDir tmp;
  const LoadedRecording rec = SampleRecording();
  const fs::path p = tmp.path() / "rec.mcap";
  WriteMcapRecording(rec, p);
  RecordingReader reader(p);
  ASSERT_TRUE(reader.is_mcap());
  EXPECT_EQ(reader.index()["domain"], 7);
  EXPECT_EQ(reader.index()["start_time_ns"], rec.index["start_time_ns"]);
  for (const std::string topic :
       {"formation/world_tick", "formation/robot_output", "formation/ready"}) {
    const auto& want = rec.topics.at(topic);
    const auto& got = reader.Samples(topic);
    ASSERT_EQ(got.size(), want.size()) << topic;
    for (std::size_t i = 0; i < want.size(); ++i) {
      EXPECT_EQ(got[i].valid, want[i].valid);
      EXPECT_EQ(got[i].data.dump(), want[i].data.dump()) << topic << " " << i;
      EXPECT_NEAR(got[i].t_s, want[i].t_s, 1e-9);  // log time in whole ns
      EXPECT_EQ(got[i].instance_state, want[i].instance_state);
    }
  }
  EXPECT_EQ(reader.Samples("formation/robot_output").back().source_timestamp_ns, 1234);
  EXPECT_TRUE(reader.Samples("formation/mission").empty());
}

TEST(McapRecording, ChannelsSchemasAndTimes) {
  TempDir tmp;
  const LoadedRecording rec = SampleRecording();
  const fs::path p = tmp.path() / "rec.mcap";
  WriteMcapRecording(rec, p);
  const mcap::File f = mcap::Read(p);
  std::map<std::string, const mcap::Channel*> by_topic;
  for (const auto& [id, ch] : f.channels) by_topic[ch.topic] = &ch;
  ASSERT_EQ(by_topic.size(), 4u);  // 3 topics + the state-change channel
  ASSERT_TRUE(by_topic.count(kMcapStateTopic));
  for (const std::string topic :
       {"formation/world_tick", "formation/robot_output", "formation/ready"}) {
    const mcap::Channel& ch = *by_topic.at(topic);
    EXPECT_EQ(ch.message_encoding, "json");
    const mcap::Schema& s = f.schemas.at(ch.schema_id);
    EXPECT_EQ(s.encoding, "jsonschema");
    EXPECT_EQ(s.name, std::string(FindProjectTopic(topic)->type_name));
    EXPECT_EQ(Json::parse(s.data), TopicJsonSchema(topic));
  }
  // Log time = start + reception; publish time = sim time; in reception order.
  const long long start = rec.index["start_time_ns"].get<long long>();
  uint64_t last = 0;
  const uint16_t tick_channel = by_topic.at("formation/world_tick")->id;
  long long k = 0;
  for (const mcap::Message& m : f.messages) {
    EXPECT_GE(m.log_time_ns, last);
    last = m.log_time_ns;
    if (m.channel != tick_channel) continue;
    EXPECT_EQ(m.log_time_ns, static_cast<uint64_t>(start + std::llround((0.5 + k * 0.001) * 1e9)));
    EXPECT_EQ(m.publish_time_ns, static_cast<uint64_t>(std::llround(k * 0.01 * 1e9)));
    EXPECT_EQ(m.sequence, static_cast<uint32_t>(k));
    ++k;
  }
  EXPECT_EQ(k, 30);
}

TEST(McapRecording, ForeignChannelsAreSkippedAndWrongEncodingsRejected) {
  TempDir tmp;
  const fs::path p = tmp.path() / "foreign.mcap";
  {
    mcap::Writer w(p, "someone else");
    const uint16_t other = w.AddChannel(0, "/camera", "cdr");
    w.WriteMessage(other, 0, 10, 10, "\x01\x02");
    w.Finish();
  }
  RecordingReader reader(p);  // no formation_spy metadata: a minimal index
  EXPECT_EQ(reader.index()["format"], kRecordingFormat);
  EXPECT_TRUE(reader.Samples("formation/world_tick").empty());

  const fs::path q = tmp.path() / "cdr_tick.mcap";
  {
    mcap::Writer w(q, "someone else");
    const uint16_t tick = w.AddChannel(0, "formation/world_tick", "cdr");
    w.WriteMessage(tick, 0, 10, 10, "\x01\x02");
    w.Finish();
  }
  EXPECT_THROW(RecordingReader r(q), SpyError);

  const fs::path j = tmp.path() / "not_json.mcap";
  {
    mcap::Writer w(j, "someone else");
    const uint16_t tick = w.AddChannel(0, "formation/world_tick", "json");
    w.WriteMessage(tick, 0, 10, 10, "{not json");
    w.Finish();
  }
  EXPECT_THROW(RecordingReader r(j), SpyError);
}

TEST(McapRecording, LiveWriterFlushesWholeChunksAndAFileWithoutFooterIsTruncated) {
  TempDir tmp;
  const fs::path p = tmp.path() / "live.mcap";
  std::vector<const TopicSpec*> specs = {FindProjectTopic("formation/world_tick")};
  {
    McapRecordingWriter w(p, specs, 1'000'000'000LL);
    formation_msgs_WorldTick t{};
    RecordedSample s;
    s.t_s = 0.25;
    s.data = ToJson(t);
    w.Add("formation/world_tick", s);
    w.Flush();  // as the recorder does every 500 ms; then the process "dies"
  }
  const std::string bytes = Slurp(p);
  EXPECT_GT(bytes.size(), 100u);  // header and one chunk are on disk
  try {
    RecordingReader r(p);
    FAIL() << "accepted a file without footer";
  } catch (const SpyError& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace formation::spy
