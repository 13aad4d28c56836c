// formation_spy record DIR | --format mcap FILE: every project topic of a
// run to JSON lines (recording.hpp) or to one MCAP file (mcap_recording.hpp).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>

#include "commands.hpp"
#include "formation_io/run_directory.hpp"
#include "formation_transport/topics.hpp"
#include "mcap_recording.hpp"
#include "project_topics.hpp"
#include "recording.hpp"

namespace formation::spy {
namespace tp = formation::transport;
namespace runtime = formation::runtime;
namespace dds = formation::dds;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

void AddRecordOptions(CLI::App& app, RecordOptions& o) {
  app.add_option("dir", o.dir,
                 "recording directory to write (created if missing); with --format mcap the MCAP "
                 "file to write")
      ->required();
  app.add_option("--format", o.format,
                 "jsonl: a directory of JSON-lines files plus recording.json (default); mcap: one "
                 "MCAP file (JSON messages with JSON Schemas, for Foxglove / Lichtblick)")
      ->check(CLI::IsMember({"jsonl", "mcap"}));
  AddDdsOptions(app, o.dds);
  app.add_option("--duration", o.duration_s, "stop after this long [s] (default: until Ctrl-C)")
      ->check(CLI::PositiveNumber);
  app.add_flag(
      "--until-done", o.until_done,
      "stop when the world has finished: its formation/world_tick writer was matched and is "
      "gone (a whole run, started before the run)");
  app.add_option("--topics", o.topics, "only these topics (default: all five project topics)")
      ->delimiter(',');
  app.add_flag("--force", o.force, "replace an existing recording in DIR (or the MCAP file)");
  app.add_flag("-q,--quiet", o.quiet, "no summary on stderr");
  app.add_flag("--scene", o.scene,
               "MCAP only: write the scene channels too (scene/robots, scene/agents, "
               "scene/formation, scene/obstacles in foxglove.SceneUpdate, tf in "
               "foxglove.FrameTransforms), for Foxglove's 3D panel");
  app.add_option("--scene-rate", o.scene_rate_hz,
                 "with --scene: scene messages per second of sim time [Hz] (default 10)")
      ->check(CLI::Range(0.1, 1000.0));
  app.add_option("--scenario", o.scenario,
                 "with --scene: the run's scenario file (the agent charge q for r*, the robots' "
                 "footprint radius: bodies drawn only with it)")
      ->check(CLI::ExistingFile);
}

namespace {

std::string IsoTime(long long ns) {
  const std::time_t secs = static_cast<std::time_t>(ns / 1'000'000'000LL);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[80];
  std::snprintf(out, sizeof out, "%s.%03lldZ", buf, (ns / 1'000'000LL) % 1000);
  return out;
}

std::string HostName() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "";
  return buf;
}

struct Channel {
  std::unique_ptr<Tap> tap;
  std::unique_ptr<dds::ReadCondition> condition;
  std::unique_ptr<LineFile> file;  ///< jsonl only
  long long samples = 0;
  long long state_changes = 0;
};

}  // namespace

int RunRecord(const RecordOptions& o, runtime::ShutdownSignals& signals) {
  const std::vector<const TopicSpec*> specs = SelectTopics(o.topics);
  bool has_tick = false;
  for (const TopicSpec* s : specs) has_tick = has_tick || s->name == tp::kWorldTickTopic;
  if (o.until_done && !has_tick)
    throw SpyError(kUsage, "--until-done needs formation/world_tick in --topics");

  const bool as_mcap = o.format == "mcap";
  if (o.scene && !as_mcap) throw SpyError(kUsage, "--scene: only with --format mcap");
  const SceneChannelParams scene_params = SceneParamsFromScenario(o.scenario, o.scene_rate_hz);
  const fs::path dir(o.dir);  // the directory, or the MCAP file
  std::error_code ec;
  if (as_mcap) {
    if (fs::is_directory(dir)) throw SpyError(kUsage, dir.string() + " is a directory, not a file");
    if (fs::exists(dir) && !o.force)
      throw SpyError(kUsage, dir.string() + " already exists (use --force to replace it)");
    if (fs::exists(dir) && fs::file_size(dir, ec) > 0 && !IsMcapFile(dir))
      throw SpyError(kUsage, dir.string() + " exists and is not an MCAP file: not replaced");
    if (dir.has_parent_path()) {
      fs::create_directories(dir.parent_path(), ec);
      if (ec)
        throw SpyError(kFailure,
                       "cannot create " + dir.parent_path().string() + ": " + ec.message());
    }
  } else {
    if (fs::exists(dir / kRecordingIndex) && !o.force) {
      throw SpyError(kUsage,
                     dir.string() + " already holds a recording (use --force to replace it)");
    }
    if (fs::exists(dir) && !fs::is_directory(dir))
      throw SpyError(kUsage, dir.string() + " is not a directory");
    fs::create_directories(dir, ec);
    if (ec) throw SpyError(kFailure, "cannot create " + dir.string() + ": " + ec.message());
    if (o.force) {
      for (const TopicSpec& t : ProjectTopics()) fs::remove(dir / RecordingFileName(t.name), ec);
    }
  }

  Session session(o.dds, signals);
  std::vector<Channel> channels;
  for (const TopicSpec* spec : specs) {
    Channel c;
    c.tap = MakeTap(session.participant(), *spec, /*best_effort=*/false);
    c.condition = std::make_unique<dds::ReadCondition>(c.tap->reader(), DDS_ANY_STATE);
    if (!as_mcap) c.file = std::make_unique<LineFile>(dir / RecordingFileName(spec->name));
    session.waitset().Attach(*c.condition, static_cast<dds_attach_t>(channels.size() + 1));
    channels.push_back(std::move(c));
  }

  const long long start_ns = NowNs();
  const Clock::time_point start = Clock::now();
  std::unique_ptr<McapRecordingWriter> mcap;
  if (as_mcap) mcap = std::make_unique<McapRecordingWriter>(dir, specs, start_ns);
  if (mcap && o.scene) mcap->AddSceneChannels(scene_params);
  auto index = [&](bool complete, const std::string& stopped_by) {
    Json j;
    j["format"] = kRecordingFormat;
    j["version"] = kRecordingVersion;
    j["domain"] = o.dds.domain;
    j["start_time_ns"] = start_ns;
    j["start_time"] = IsoTime(start_ns);
    j["duration_s"] = std::chrono::duration<double>(Clock::now() - start).count();
    j["complete"] = complete;
    j["stopped_by"] = stopped_by.empty() ? Json(nullptr) : Json(stopped_by);
    j["host"] = HostName();
    j["recorder_pid"] = static_cast<long long>(getpid());
    Json topics = Json::array();
    for (const Channel& c : channels) {
      Json t;
      t["name"] = c.tap->spec().name;
      t["type"] = c.tap->spec().type_name;
      if (!as_mcap) t["file"] = RecordingFileName(c.tap->spec().name);
      t["samples"] = c.samples;
      t["state_changes"] = c.state_changes;
      topics.push_back(t);
    }
    j["topics"] = topics;
    return j;
  };
  // A JSON-lines recording that never gets its final index was cut short (an
  // MCAP file then has no footer).
  if (!as_mcap) io::WriteFileAtomically(dir / kRecordingIndex, index(false, "").dump(2) + "\n");

  auto drain = [&] {
    for (Channel& c : channels) {
      c.tap->Take([&](const Json& data, bool valid, const dds_sample_info_t& info) {
        if (mcap) {
          RecordedSample s;
          s.t_s = std::chrono::duration<double>(Clock::now() - start).count();
          s.source_timestamp_ns = info.source_timestamp;
          s.valid = valid;
          if (!valid)
            s.instance_state =
                info.instance_state == DDS_IST_NOT_ALIVE_DISPOSED ? "disposed" : "no_writers";
          s.data = data;
          mcap->Add(std::string(c.tap->spec().name), s);
          ++(valid ? c.samples : c.state_changes);
          return;
        }
        Json line;
        line["t_s"] = std::chrono::duration<double>(Clock::now() - start).count();
        line["source_timestamp_ns"] = info.source_timestamp;
        if (valid) {
          line["sample"] = data;
          ++c.samples;
        } else {
          line["instance_state"] =
              info.instance_state == DDS_IST_NOT_ALIVE_DISPOSED ? "disposed" : "no_writers";
          line["key"] = data;
          ++c.state_changes;
        }
        c.file->Append(line.dump());
      });
    }
  };

  const Clock::time_point until =
      o.duration_s > 0 ? start + Seconds(o.duration_s) : Clock::time_point::max();
  Clock::time_point next_flush = start + std::chrono::milliseconds(500);
  Channel* tick = nullptr;
  for (Channel& c : channels) {
    if (c.tap->spec().name == tp::kWorldTickTopic) tick = &c;
  }
  bool world_seen = false;
  std::string stopped_by;
  if (!o.quiet) {
    std::fprintf(
        stderr, "formation_spy record: recording %zu topic%s of domain %d into %s%s\n",
        channels.size(), channels.size() == 1 ? "" : "s", o.dds.domain, dir.c_str(),
        o.until_done ? " until the world has finished" : (o.duration_s > 0 ? "" : " until Ctrl-C"));
  }
  for (;;) {
    drain();
    const Clock::time_point now = Clock::now();
    if (now >= next_flush) {
      if (mcap) mcap->Flush();
      for (Channel& c : channels) {
        if (c.file) c.file->Flush();
      }
      next_flush = now + std::chrono::milliseconds(500);
    }
    if (session.Stopped()) {
      stopped_by = "signal";
      break;
    }
    if (now >= until) {
      stopped_by = "duration";
      break;
    }
    if (o.until_done && tick != nullptr) {
      const uint32_t writers = tick->tap->MatchedWriters();
      if (writers > 0) world_seen = true;
      if (world_seen && writers == 0) {
        stopped_by = "world_finished";
        break;
      }
    }
    const auto left = until - now;
    session.Wait(std::min<dds::Duration>(std::chrono::milliseconds(100),
                                         std::chrono::duration_cast<dds::Duration>(left)));
  }
  drain();
  if (mcap) {
    mcap->Finish(index(true, stopped_by));
  } else {
    for (Channel& c : channels) c.file->Close();
    io::WriteFileAtomically(dir / kRecordingIndex, index(true, stopped_by).dump(2) + "\n");
  }
  if (!o.quiet) {
    std::string counts;
    for (const Channel& c : channels) {
      counts += "\n  " + std::string(c.tap->spec().name) + ": " + std::to_string(c.samples) +
                " samples" +
                (c.state_changes ? ", " + std::to_string(c.state_changes) + " state changes" : "");
    }
    std::fprintf(stderr, "formation_spy record: stopped (%s) after %.2f s:%s\n", stopped_by.c_str(),
                 std::chrono::duration<double>(Clock::now() - start).count(), counts.c_str());
  }
  return kOk;
}

}  // namespace formation::spy
