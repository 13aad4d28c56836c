// formation_spy convert IN OUT: a JSON-lines recording directory to an MCAP
// file, or an MCAP recording back to a JSON-lines directory (the direction
// follows from IN, told apart by the MCAP magic bytes). The output is written
// under a temporary name and renamed when complete: a failed conversion
// leaves no partial output.
#include <unistd.h>

#include <filesystem>

#include "commands.hpp"
#include "formation_io/run_directory.hpp"
#include "mcap_recording.hpp"
#include "project_topics.hpp"
#include "recording.hpp"

namespace formation::spy {
namespace fs = std::filesystem;

void AddConvertOptions(CLI::App& app, ConvertOptions& o) {
  app.add_option("in", o.in, "a recording: a directory (formation_spy record) or an MCAP file")
      ->required()
      ->check(CLI::ExistingPath);
  app.add_option("out", o.out,
                 "what to write: an MCAP file if IN is a directory, a recording directory if IN "
                 "is an MCAP file")
      ->required();
  app.add_flag("--force", o.force,
               "replace an existing OUT (an MCAP file or a recording directory)");
}

namespace {

/// The project topics a recording holds, in ProjectTopics order.
std::vector<const TopicSpec*> RecordedTopics(const Json& index) {
  std::vector<const TopicSpec*> out;
  if (!index.contains("topics") || !index["topics"].is_array()) return out;
  for (const TopicSpec& t : ProjectTopics()) {
    for (const Json& entry : index["topics"]) {
      if (entry.is_object() && entry.value("name", "") == t.name) {
        out.push_back(&t);
        break;
      }
    }
  }
  return out;
}

/// Refuses or clears an existing OUT (only something that is a recording).
void PrepareOut(const fs::path& out, bool force, bool out_is_mcap) {
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  try {
    io::PrepareOutputDirectory(out, force);  // the rule of every program's output
  } catch (const io::OutputExists& e) {
    throw SpyError(kUsage, e.what());
  }
  if (out_is_mcap) {
    if (!IsMcapFile(out))
      throw SpyError(kUsage, out.string() + " exists and is not an MCAP file: not replaced");
    fs::remove(out, ec);
  } else {
    if (!fs::is_directory(out) || !fs::exists(out / kRecordingIndex))
      throw SpyError(kUsage,
                     out.string() + " exists and is not a recording directory: not replaced");
    fs::remove_all(out, ec);
  }
  if (ec) throw SpyError(kFailure, "cannot remove " + out.string() + ": " + ec.message());
}

void WriteJsonLines(const LoadedRecording& rec, const fs::path& dir) {
  fs::create_directories(dir);
  Json index = rec.index;
  Json topics = Json::array();
  for (const TopicSpec& t : ProjectTopics()) {
    auto it = rec.topics.find(std::string(t.name));
    if (it == rec.topics.end()) continue;
    LineFile file(dir / RecordingFileName(t.name));
    long long samples = 0, states = 0;
    for (const RecordedSample& s : it->second) {
      Json line;
      line["t_s"] = s.t_s;
      line["source_timestamp_ns"] = s.source_timestamp_ns;
      if (s.valid) {
        line["sample"] = s.data;
        ++samples;
      } else {
        line["instance_state"] = s.instance_state;
        line["key"] = s.data;
        ++states;
      }
      file.Append(line.dump());
    }
    file.Close();
    topics.push_back({{"name", t.name},
                      {"type", t.type_name},
                      {"file", RecordingFileName(t.name)},
                      {"samples", samples},
                      {"state_changes", states}});
  }
  index["topics"] = topics;
  io::WriteFileAtomically(dir / kRecordingIndex, index.dump(2) + "\n");
}

}  // namespace

int RunConvert(const ConvertOptions& o) {
  const fs::path in(o.in), out(o.out);
  RecordingReader reader(in);  // reads and checks an MCAP input whole
  const bool to_mcap = !reader.is_mcap();
  if (fs::weakly_canonical(in) == fs::weakly_canonical(out))
    throw SpyError(kUsage, "IN and OUT are the same path");
  PrepareOut(out, o.force, to_mcap);

  LoadedRecording rec;
  rec.index = reader.index();
  const std::vector<const TopicSpec*> specs =
      to_mcap ? RecordedTopics(rec.index) : std::vector<const TopicSpec*>{};
  if (to_mcap) {
    for (const TopicSpec* t : specs)
      rec.topics[std::string(t->name)] = reader.Samples(std::string(t->name));
    for (Json& t : rec.index["topics"]) {
      if (t.is_object()) t.erase("file");
    }
  } else {
    for (const TopicSpec& t : ProjectTopics()) {
      const std::vector<RecordedSample>& s = reader.Samples(std::string(t.name));
      bool listed = false;
      for (const Json& entry : rec.index.value("topics", Json::array()))
        listed = listed || (entry.is_object() && entry.value("name", "") == t.name);
      if (listed || !s.empty()) rec.topics[std::string(t.name)] = s;
    }
  }
  rec.index["converted_from"] = fs::absolute(in).string();

  const fs::path tmp = out.string() + ".partial-" + std::to_string(getpid());
  std::error_code ec;
  fs::remove_all(tmp, ec);
  try {
    if (to_mcap) {
      WriteMcapRecording(rec, tmp);
    } else {
      WriteJsonLines(rec, tmp);
    }
    fs::rename(tmp, out);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  std::size_t n = 0;
  for (const auto& [name, samples] : rec.topics) n += samples.size();
  std::fprintf(stderr, "formation_spy convert: wrote %s (%zu records of %zu topics, %s)\n",
               out.c_str(), n, rec.topics.size(), to_mcap ? "MCAP" : "JSON lines");
  return kOk;
}

}  // namespace formation::spy
