// Writes the message seeds of the fuzz corpus (tests/fuzz/corpus/<target>/
// seed_*): valid samples of every topic, as Cyclone puts them on the wire,
// made from scenario files the way the nodes make them (MissionFromScenario,
// ObstacleSetFromScenario, MakeRobotOutput after real steps, the first world
// tick, Ready announcements). Each comes in the three encodings a reader
// accepts: XCDR1 little endian (what Cyclone writes here), XCDR1 big endian
// and XCDR2 little endian. Every seed is decoded again before it is written.
// A developer tool, not a test (the seeds are in the source tree):
//
//   fuzz_make_seeds CORPUS_DIR SCENARIO.yaml...
#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsi/ddsi_serdata_default.h>
#include <dds/ddsi/q_protocol.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "formation/team.hpp"
#include "formation_io/scenario_file.hpp"
#include "formation_transport/barrier.hpp"
#include "formation_transport/convert.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace formation;
namespace tp = formation::transport;
namespace fs = std::filesystem;

enum class Encoding { kXcdr1Le, kXcdr1Be, kXcdr2Le };

std::vector<std::uint8_t> EncodeAs(const fuzz::CdrCodec& codec, const void* sample, Encoding e) {
  if (e == Encoding::kXcdr1Le) return codec.Encode(sample);
  const auto* type = reinterpret_cast<const ddsi_sertype_default*>(codec.Sertype());
  std::vector<std::uint8_t> out;
  bool ok = false;
  if (e == Encoding::kXcdr1Be) {
    dds_ostreamBE_t os;
    dds_ostreamBE_init(&os, 0, CDR_ENC_VERSION_1);
    ok = dds_stream_write_sampleBE(&os, sample, type);
    out = {0x00, 0x00, 0x00, 0x00};  // CDR_BE
    out.insert(out.end(), os.x.m_buffer, os.x.m_buffer + os.x.m_index);
    dds_ostreamBE_fini(&os);
  } else {
    dds_ostreamLE_t os;
    dds_ostreamLE_init(&os, 0, CDR_ENC_VERSION_2);
    ok = dds_stream_write_sampleLE(&os, sample, type);
    out = {0x00, 0x07, 0x00, 0x00};  // CDR2_LE
    out.insert(out.end(), os.x.m_buffer, os.x.m_buffer + os.x.m_index);
    dds_ostreamLE_fini(&os);
  }
  if (!ok) return {};
  // Pad to 4 bytes and say so in the options, as writers do.
  const std::size_t pad = (4 - (out.size() - 4) % 4) % 4;
  out.insert(out.end(), pad, 0);
  out[3] = static_cast<std::uint8_t>(pad);
  return out;
}

int g_written = 0;

template <class T>
void Write(const fs::path& dir, const std::string& name, const fuzz::CdrCodec& codec,
           const T& sample) {
  fs::create_directories(dir);
  const std::vector<std::uint8_t> native = codec.Encode(&sample);
  const char* suffix[] = {"xcdr1le", "xcdr1be", "xcdr2le"};
  int i = 0;
  for (Encoding e : {Encoding::kXcdr1Le, Encoding::kXcdr1Be, Encoding::kXcdr2Le}) {
    const std::vector<std::uint8_t> bytes = EncodeAs(codec, &sample, e);
    fuzz::Decoded<T> back(codec);
    if (bytes.empty() || !back.From(bytes.data(), bytes.size()) || codec.Encode(&*back) != native) {
      std::fprintf(stderr, "make_seeds: %s (%s) does not survive the round trip\n", name.c_str(),
                   suffix[i]);
      std::exit(1);
    }
    std::ofstream(dir / ("seed_" + name + "_" + suffix[i]), std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()),
               static_cast<std::streamsize>(bytes.size()));
    ++g_written;
    ++i;
  }
}

void SeedsOf(const fs::path& corpus, const std::string& path) {
  static const fuzz::CdrCodec mission_codec(formation_msgs_Mission_desc);
  static const fuzz::CdrCodec obstacles_codec(formation_msgs_ObstacleSet_desc);
  static const fuzz::CdrCodec tick_codec(formation_msgs_WorldTick_desc);
  static const fuzz::CdrCodec output_codec(formation_msgs_RobotOutput_desc);
  const Scenario s = io::LoadScenario(path);
  const std::string stem = fs::path(path).stem().string();

  std::vector<formation_msgs_Waypoint> wp;
  Write(corpus / "mission", stem, mission_codec, tp::MissionFromScenario(s, wp));
  std::vector<formation_msgs_Obstacle> obs;
  Write(corpus / "obstacles", stem, obstacles_codec, tp::ObstacleSetFromScenario(s, obs));

  // Some steps of the simulator, then the tick and each robot's output there.
  std::vector<formation_msgs_RobotPose> poses;
  std::vector<formation_msgs_RobotOutput> outputs;
  const long long k = std::min<long long>(s.StepCount() - 1, 250);
  std::vector<TeamEvent> events;
  if (s.kind == ScenarioKind::kNavigation) {
    TeamState st = MakeTeamState(s);
    while (st.step < k) StepTeam(s, st, events);
    for (const TeamMember& m : st.members) {
      poses.push_back({m.robot_id, m.active, m.agent.p_m.x(), m.agent.p_m.y(), 0.0, 0.0, 0.0});
      outputs.push_back(tp::MakeRobotOutput(m.robot_id, k, k * s.navigation.sample_time_s, m.agent,
                                            m.centre, s.navigation, nullptr));
    }
  } else {
    const OnboardModel model = s.Onboard();
    RobotTeamState st = MakeRobotTeamState(s);
    std::vector<MemberSample> samples;
    while (st.step < k) StepRobotTeam(s, model, st, events, samples);
    for (std::size_t i = 0; i < st.members.size(); ++i) {
      const RobotMember& m = st.members[i];
      poses.push_back({m.robot_id, m.active, m.pose.x_m, m.pose.y_m, m.pose.theta_rad, m.pose.v_mps,
                       m.pose.omega_radps});
      const OnboardOutput* o = i < samples.size() ? &samples[i].out : nullptr;
      outputs.push_back(tp::MakeRobotOutput(m.robot_id, k, k * s.navigation.sample_time_s,
                                            m.onboard.agent, m.onboard.centre, model.navigation,
                                            o));
    }
  }
  formation_msgs_WorldTick tick{};
  tick.step = k;
  tick.time_s = k * s.navigation.sample_time_s;
  tick.robots._maximum = tick.robots._length = static_cast<std::uint32_t>(poses.size());
  tick.robots._buffer = poses.data();
  Write(corpus / "world_tick", stem, tick_codec, tick);
  // The same tick in exchange relay, one step later: every active robot's
  // output of step k relayed in tick k + 1.
  std::vector<formation_msgs_RelayedState> relayed;
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    if (poses[i].active) relayed.push_back(tp::RelayedFromOutput(outputs[i]));
  }
  tick.step = k + 1;
  tick.time_s = (k + 1) * s.navigation.sample_time_s;
  tick.relayed._maximum = tick.relayed._length = static_cast<std::uint32_t>(relayed.size());
  tick.relayed._buffer = relayed.data();
  Write(corpus / "world_tick", stem + "_relay", tick_codec, tick);
  Write(corpus / "robot_output", stem + "_robot" + std::to_string(outputs.front().robot_id),
        output_codec, outputs.front());
}

void ReadySeeds(const fs::path& corpus) {
  static const fuzz::CdrCodec codec(formation_msgs_Ready_desc);
  struct Node {
    const char* node;
    const char* role;
    int id;
  };
  for (const Node& n :
       {Node{"world", "world", -1}, Node{"planner", "planner", -1}, Node{"robot_3", "robot", 3},
        Node{"formation_spy_0123456789_0123456789_0123456789_0123456789_012345", "tool", -1}}) {
    formation_msgs_Ready r{};
    std::strncpy(r.node, n.node, sizeof r.node - 1);
    std::strncpy(r.role, n.role, sizeof r.role - 1);
    r.robot_id = n.id;
    r.pid = 4242;
    Write(corpus / "ready", n.node[0] == 'f' ? "longest_name" : n.node, codec, r);
  }
}

void NumberSeeds(const fs::path& corpus) {
  const fs::path dir = corpus / "number_format";
  fs::create_directories(dir);
  const std::vector<std::pair<std::string, std::vector<double>>> sets = {
      {"ordinary", {0.0, -0.0, 1.0, -1.5, 0.1, 1.3411098864679367, 123456789.0, 9999999999.5}},
      {"ties_and_powers",
       {1e10, 1e-5, 1e-4, 0.00012345678905, 12345678905.0, 9.9999999995, 1e38, 1e-13}},
      {"extremes", {1e308, -1e-308, 4.9e-324, 1.7976931348623157e308, 2.2250738585072014e-308}}};
  for (const auto& [name, values] : sets) {
    std::ofstream(dir / ("seed_" + name), std::ios::binary)
        .write(reinterpret_cast<const char*>(values.data()),
               static_cast<std::streamsize>(values.size() * sizeof(double)));
    ++g_written;
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR SCENARIO.yaml...\n", argv[0]);
    return 2;
  }
  const fs::path corpus = argv[1];
  for (int i = 2; i < argc; ++i) SeedsOf(corpus, argv[i]);
  ReadySeeds(corpus);
  NumberSeeds(corpus);
  std::printf("make_seeds: %d seeds in %s\n", g_written, corpus.c_str());
  return 0;
}
