#include "formation_io/scenario_file.hpp"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include "formation/law_registry.hpp"
#include "formation/robot_presets.hpp"
#include "formation/safety.hpp"
#include "formation_io/law_plugin.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

namespace formation::io {

ScenarioError::ScenarioError(const std::string& message) : std::runtime_error(Printable(message)) {}

namespace {
std::string PrintableLines(const std::vector<std::string>& messages) {
  std::string text;
  for (const std::string& m : messages) {
    if (!text.empty()) text += '\n';
    text += Printable(m);
  }
  return text;
}
}  // namespace

ScenarioError::ScenarioError(const std::vector<std::string>& messages)
    : std::runtime_error(PrintableLines(messages)) {}

namespace {

/// "SOURCE:LINE:COL: " of a yaml-cpp mark (lines and columns from 1).
std::string Where(const std::string& source, const YAML::Mark& mark) {
  std::ostringstream out;
  out << source;
  if (mark.line >= 0) out << ":" << mark.line + 1 << ":" << mark.column + 1;
  out << ": ";
  return out.str();
}

/// Walks the parser's events (each node once, aliases not expanded) and
/// throws on the first key that its mapping already has.
class DuplicateKeyCheck : public YAML::EventHandler {
 public:
  explicit DuplicateKeyCheck(const std::string& source) : source_(source) {}

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { Leaf(mark, "~", true); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { Leaf(mark, "*alias", false); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                const std::string& value) override {
    Leaf(mark, value, true);
  }
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    Open(false);
  }
  void OnSequenceEnd() override { Close(); }
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    Open(true);
  }
  void OnMapEnd() override { Close(); }

 private:
  struct Frame {
    bool map = false;
    bool expect_key = true;                 ///< map: the next node is a key
    long index = 0;                         ///< sequence: index of the next item
    std::string key;                        ///< map: the key of the value being read
    std::map<std::string, int> first_line;  ///< map: keys seen, line (from 1)
  };

  /// KEY path of `key` in the innermost mapping: robots[1].position_m.
  std::string Path(const std::string& key) const {
    std::string path;
    for (size_t i = 0; i + 1 < stack_.size(); ++i) {
      const Frame& f = stack_[i];
      if (f.map) {
        path += (path.empty() ? "" : ".") + f.key;
      } else {
        path += "[" + std::to_string(f.index) + "]";
      }
    }
    return path + (path.empty() ? "" : ".") + key;
  }

  void Leaf(const YAML::Mark& mark, const std::string& text, bool plain_key) {
    if (stack_.empty()) return;
    Frame& f = stack_.back();
    if (!f.map) {
      ++f.index;
      return;
    }
    if (!f.expect_key) {
      f.expect_key = true;
      return;
    }
    f.expect_key = false;
    f.key = text;
    if (!plain_key) return;  // an alias as a key: reported by the scenario's checks
    const auto [it, inserted] = f.first_line.emplace(text, mark.line + 1);
    if (!inserted) {
      throw ScenarioError(Where(source_, mark) + Path(text) + ": duplicate key, first at line " +
                          std::to_string(it->second));
    }
  }

  void Open(bool map) {
    if (!stack_.empty() && stack_.back().map && stack_.back().expect_key) {
      stack_.back().key = "?";  // a list or mapping as a key
    }
    Frame frame;
    frame.map = map;
    stack_.push_back(std::move(frame));
  }

  void Close() {
    stack_.pop_back();
    if (stack_.empty()) return;
    Frame& f = stack_.back();
    if (!f.map) {
      ++f.index;
    } else {
      f.expect_key = !f.expect_key;
    }
  }

  const std::string& source_;
  std::vector<Frame> stack_;
};

/// Distance between two key names: insertions, deletions, substitutions
/// and swaps of two neighbours each count one (center_m -> centre_m: 1).
int EditDistance(const std::string& a, const std::string& b) {
  const size_t n = a.size(), m = b.size();
  std::vector<std::vector<int>> d(n + 1, std::vector<int>(m + 1, 0));
  for (size_t i = 0; i <= n; ++i) d[i][0] = static_cast<int>(i);
  for (size_t j = 0; j <= m; ++j) d[0][j] = static_cast<int>(j);
  for (size_t i = 1; i <= n; ++i) {
    for (size_t j = 1; j <= m; ++j) {
      const int cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[n][m];
}

/// The valid key closest to `name`, or "" when none is close (at most two
/// edits, or a third of the name for long names).
std::string Suggestion(const std::string& name, const std::vector<std::string>& valid) {
  std::string best;
  int best_distance = std::max<int>(2, static_cast<int>(name.size()) / 3) + 1;
  for (const std::string& candidate : valid) {
    const int d = EditDistance(name, candidate);
    if (d < best_distance) {
      best = candidate;
      best_distance = d;
    }
  }
  return best;
}

/// The files a scenario was read from and the errors found in them. Each
/// file after the first is parsed with blank lines in front, so that the
/// line of a node's mark says which file it came from (Where).
class Diagnostics {
 public:
  /// Registers a file of `line_count` lines; returns the number of blank
  /// lines to put in front of its text.
  int AddFile(const std::string& path, int line_count) {
    const int first = next_line_;
    files_.push_back({path, first});
    next_line_ += line_count + 1;
    return first;
  }

  /// The file a mark lies in (the first one for a mark without a line).
  const std::string& FileOf(const YAML::Mark& mark) const { return files_[FileIndex(mark)].path; }

  /// "FILE:LINE:COL: " of a mark (lines and columns from 1, in its own file).
  std::string Where(const YAML::Mark& mark) const {
    const File& file = files_[FileIndex(mark)];
    std::ostringstream out;
    out << file.path;
    if (mark.line >= 0) out << ":" << mark.line - file.first_line + 1 << ":" << mark.column + 1;
    out << ": ";
    return out.str();
  }

  /// Records an error; returns its index (for Drop).
  size_t Add(const YAML::Mark& mark, const std::string& message) {
    errors_.push_back({mark.line >= 0 ? mark.line : -1, mark.column, message, false});
    return errors_.size() - 1;
  }
  /// Withdraws an error that another one explains better.
  void Drop(size_t index) { errors_[index].dropped = true; }

  size_t Count() const {
    return static_cast<size_t>(
        std::count_if(errors_.begin(), errors_.end(), [](const Entry& e) { return !e.dropped; }));
  }

  /// Throws every recorded error at once, in file order, one per line (at
  /// most kMaxScenarioErrors of them).
  void ThrowIfAny() const {
    std::vector<Entry> shown;
    for (const Entry& e : errors_) {
      if (!e.dropped) shown.push_back(e);
    }
    if (shown.empty()) return;
    std::stable_sort(shown.begin(), shown.end(), [](const Entry& a, const Entry& b) {
      return std::make_pair(a.line, a.column) < std::make_pair(b.line, b.column);
    });
    std::vector<std::string> lines;
    for (const Entry& e : shown) {
      if (std::find(lines.begin(), lines.end(), e.message) == lines.end())
        lines.push_back(e.message);
    }
    if (lines.size() > kMaxScenarioErrors) {
      const size_t more = lines.size() - kMaxScenarioErrors;
      lines.resize(kMaxScenarioErrors);
      lines.push_back("(" + std::to_string(more) + " more errors not shown)");
    }
    throw ScenarioError(lines);
  }

 private:
  struct File {
    std::string path;
    int first_line = 0;  ///< global line (from 0) of the file's first line
  };
  struct Entry {
    int line = -1, column = -1;  ///< global position, for the order
    std::string message;
    bool dropped = false;
  };

  size_t FileIndex(const YAML::Mark& mark) const {
    size_t index = 0;
    for (size_t i = 0; i < files_.size(); ++i) {
      if (mark.line >= files_[i].first_line) index = i;
    }
    return index;
  }

  std::vector<File> files_;
  std::vector<Entry> errors_;
  int next_line_ = 0;
};

/// What Fields::Fail throws: one error, recorded by the section that runs it.
struct FieldError {
  YAML::Mark mark;
  std::string message;
};

/// Runs one part of the scenario (a section, a list item); an error it
/// throws is recorded and the parse goes on with the next part.
template <typename Body>
void Part(Diagnostics& diag, Body&& body) {
  try {
    body();
  } catch (const FieldError& e) {
    diag.Add(e.mark, e.message);
  } catch (const ScenarioError& e) {
    diag.Add(YAML::Mark::null_mark(), e.what());
  }
}

/// A YAML mapping whose keys are consumed one by one; whatever is left
/// over at the end is an unknown key and an error. A key is known where the
/// parser reads it (Take, Has, or one of the typed readers): adding a key to
/// a section is the one line that reads it. Errors of values are recorded
/// (Diagnostics) and the reader returns the fallback, so a file's errors are
/// all reported at once; Fail is for what cannot go on.
class Fields {
 public:
  Fields(const YAML::Node& node, std::string path, Diagnostics& diag)
      : node_(node), path_(std::move(path)), diag_(&diag) {
    if (!node_.IsMap()) Fail(node_, path_.empty() ? "(top level)" : path_, "expected a mapping");
  }

  [[noreturn]] void Fail(const YAML::Node& at, const std::string& key,
                         const std::string& problem) const {
    throw FieldError{at.Mark(), diag_->Where(at.Mark()) + key + ": " + problem};
  }

  /// Records an error and goes on.
  size_t Error(const YAML::Node& at, const std::string& key, const std::string& problem) const {
    return diag_->Add(at.Mark(), diag_->Where(at.Mark()) + key + ": " + problem);
  }

  std::string Key(const std::string& name) const {
    return path_.empty() ? name : path_ + "." + name;
  }

  bool Has(const std::string& name) {
    Known(name);
    return static_cast<bool>(node_[name]);
  }

  /// A key that must be present; if it is not, `problem` is recorded (and
  /// withdrawn at Finish if an unknown key here is a misspelling of it).
  bool Require(const std::string& name, const std::string& problem) {
    return Require(name, problem, node_);
  }
  /// The same, the problem reported at `at`.
  bool Require(const std::string& name, const std::string& problem, const YAML::Node& at) {
    if (Has(name)) return true;
    missing_.emplace_back(name, Error(at, Key(name), problem));
    return false;
  }

  YAML::Node Take(const std::string& name) {
    Known(name);
    used_.insert(name);
    return node_[name];
  }

  double Double(const std::string& name, double fallback, double min, double max,
                bool min_open = false) {
    const YAML::Node v = Take(name);
    if (!v) return fallback;
    return Checked(fallback, [&] { return CheckDouble(v, Key(name), min, max, min_open); });
  }

  double CheckDouble(const YAML::Node& v, const std::string& key, double min, double max,
                     bool min_open = false) const {
    double x = 0.0;
    if (!v.IsScalar() || !YAML::convert<double>::decode(v, x)) Fail(v, key, "expected a number");
    if (!std::isfinite(x)) Fail(v, key, "must be finite, got " + v.Scalar());
    if (x < min || x > max || (min_open && x == min)) {
      std::ostringstream range;
      range << "out of range: " << v.Scalar() << " (allowed " << (min_open ? "(" : "[") << min
            << ", " << max << "])";
      Fail(v, key, range.str());
    }
    return x;
  }

  int Int(const std::string& name, int fallback, int min, int max) {
    const YAML::Node v = Take(name);
    if (!v) return fallback;
    return Checked(fallback, [&] { return CheckInt(v, Key(name), min, max); });
  }

  int CheckInt(const YAML::Node& v, const std::string& key, int min, int max) const {
    long long x = 0;
    if (!v.IsScalar() || !YAML::convert<long long>::decode(v, x)) {
      Fail(v, key, "expected an integer");
    }
    if (x < min || x > max) {
      Fail(v, key,
           "out of range: " + v.Scalar() + " (allowed [" + std::to_string(min) + ", " +
               std::to_string(max) + "])");
    }
    return static_cast<int>(x);
  }

  bool Bool(const std::string& name, bool fallback) {
    const YAML::Node v = Take(name);
    if (!v) return fallback;
    bool x = false;
    if (!v.IsScalar() || !YAML::convert<bool>::decode(v, x)) {
      Error(v, Key(name), "expected true or false");
      return fallback;
    }
    return x;
  }

  std::string String(const std::string& name, const std::string& fallback) {
    const YAML::Node v = Take(name);
    if (!v) return fallback;
    if (!v.IsScalar()) {
      Error(v, Key(name), "expected a string");
      return fallback;
    }
    return v.Scalar();
  }

  template <typename Enum>
  Enum Choice(const std::string& name, Enum fallback,
              std::initializer_list<std::pair<const char*, Enum>> choices) {
    const YAML::Node v = Take(name);
    if (!v) return fallback;
    std::string allowed;
    std::vector<std::string> names;
    for (const auto& [text, value] : choices) {
      if (v.IsScalar() && v.Scalar() == text) return value;
      allowed += allowed.empty() ? text : std::string(", ") + text;
      names.emplace_back(text);
    }
    std::string got;
    if (v.IsScalar()) {
      got = ", got " + v.Scalar();
      const std::string near = Suggestion(v.Scalar(), names);
      if (!near.empty()) got += " (did you mean " + near + "?)";
    }
    Error(v, Key(name), "expected one of " + allowed + got);
    return fallback;
  }

  Vec2 Vector(const std::string& name, const Vec2& fallback, double bound = 1e6) {
    const YAML::Node v = Take(name);
    if (!v) return fallback;
    return Checked(fallback, [&] { return CheckVector(v, Key(name), bound); });
  }

  Vec2 CheckVector(const YAML::Node& v, const std::string& key, double bound = 1e6) const {
    if (!v.IsSequence() || v.size() != 2) Fail(v, key, "expected [x, y]");
    return Vec2(CheckDouble(v[0], key + "[0]", -bound, bound),
                CheckDouble(v[1], key + "[1]", -bound, bound));
  }

  YAML::Node Sequence(const std::string& name) {
    const YAML::Node v = Take(name);
    if (v && !v.IsSequence()) Fail(v, Key(name), "expected a list");
    return v;
  }

  Fields Sub(const std::string& name) {
    const YAML::Node v = Take(name);
    return Fields(v ? v : YAML::Node(YAML::NodeType::Map), Key(name), *diag_);
  }

  /// Rejects every key that was not consumed, naming the closest valid key
  /// ("unknown key center_m (did you mean centre_m?)"); a missing key it is
  /// a misspelling of is then not reported as missing as well.
  void Finish(const std::string& more = "") {
    for (const auto& kv : node_) {
      // A key must be a plain name; a list or mapping as a key ({a: b}: 1)
      // is reported like any other unknown key, with its position.
      if (!kv.first.IsScalar()) {
        Error(kv.first, Key("?"), "a key must be a plain name");
        continue;
      }
      const std::string name = kv.first.Scalar();
      if (used_.count(name)) continue;
      ReportUnknown(kv.first, name, known_, more);
    }
  }

  /// Reports `name` (the key node `at`) as unknown among `valid`.
  void ReportUnknown(const YAML::Node& at, const std::string& name,
                     const std::vector<std::string>& valid, const std::string& more = "") {
    std::vector<std::string> absent;
    for (const std::string& k : valid) {
      if (!node_[k]) absent.push_back(k);
    }
    std::string near = Suggestion(name, absent);
    if (near.empty()) near = Suggestion(name, valid);
    Error(at, Key(name),
          "unknown key " + name + (near.empty() ? "" : " (did you mean " + near + "?)") + more);
    for (const auto& [missing, index] : missing_) {
      if (missing == near) diag_->Drop(index);
    }
  }

  /// The value of `check`, or `fallback` with its error recorded.
  template <typename T, typename Check>
  T Checked(const T& fallback, Check&& check) const {
    try {
      return check();
    } catch (const FieldError& e) {
      diag_->Add(e.mark, e.message);
      return fallback;
    }
  }

  const YAML::Node& node() const { return node_; }
  Diagnostics& diag() const { return *diag_; }

 private:
  void Known(const std::string& name) {
    if (std::find(known_.begin(), known_.end(), name) == known_.end()) known_.push_back(name);
  }

  YAML::Node node_;
  std::string path_;
  Diagnostics* diag_;
  std::set<std::string> used_;
  std::vector<std::string> known_;                       ///< every key asked for, in order
  std::vector<std::pair<std::string, size_t>> missing_;  ///< required keys absent, error index
};

constexpr double kBig = 1e6;

void ParseAgent(Fields f, AgentParams& a) {
  a.mass_kg = f.Double("mass_kg", a.mass_kg, 0.0, kBig, true);
  a.damping_Nspm = f.Double("damping_Nspm", a.damping_Nspm, 0.0, kBig);
  a.extra_damping_Nspm = f.Double("extra_damping_Nspm", a.extra_damping_Nspm, 0.0, kBig);
  a.charge_C = f.Double("charge_C", a.charge_C, 0.0, kBig, true);
  a.max_speed_mps = f.Double("max_speed_mps", a.max_speed_mps, 0.0, kBig);
  f.Finish();
}

double Gain(Fields& f, const std::string& name, double scaled) {
  const YAML::Node v = f.node()[name];
  if (v && v.IsScalar() && v.Scalar() == "auto") {
    f.Take(name);
    return scaled;
  }
  return f.Double(name, scaled, 0.0, kBig);
}

void ParseFormation(Fields f, FormationParams& p, RepulsionEvaluation& repulsion,
                    CentreEscapeParams& escape) {
  p.alpha_m = f.Double("alpha_m", p.alpha_m, 0.0, kBig, true);
  // Default "auto": the paper's scaling with alpha (docs/model.md#gains-scaling-with-alpha).
  p.k_sk = Gain(f, "k_sk", ScaledAttractionGain(p.alpha_m));
  p.k_r = Gain(f, "k_r", ScaledRepulsionGain(p.alpha_m));
  if (p.k_sk <= 0.0) f.Error(f.node()["k_sk"], f.Key("k_sk"), "must be > 0");
  // Approximation of the peer sum for large teams; 0 (default) = exact.
  repulsion.far_field_m = f.Double("far_field_m", repulsion.far_field_m, 0.0, kBig);
  // Remedy for the centre-trapped end state, not the paper; 0 (default) = off
  // (docs/model.md#remedy-centre-escape).
  escape.gain = f.Double("centre_escape_gain", escape.gain, 0.0, 100.0);
  escape.radius_fraction = f.Double("centre_escape_radius", escape.radius_fraction, 0.0, 1.0, true);
  f.Finish();
}

void ParseAvoidance(Fields f, AvoidanceParams& a) {
  a.k_oa = f.Double("k_oa", a.k_oa, 0.0, kBig);
  a.tau_per_m = f.Double("tau_per_m", a.tau_per_m, 0.0, kBig);
  a.k_p = f.Double("k_p", a.k_p, 0.0, kBig);
  a.min_distance_m = f.Double("min_distance_m", a.min_distance_m, 0.0, kBig, true);
  a.entry_force = f.Choice<EntryForce>(
      "entry_force", a.entry_force,
      {{"formation", EntryForce::kFormation}, {"damping", EntryForce::kDamping}});
  f.Finish();
}

void ParseLaw(Fields f, CentreLaw& law) {
  law.kind = f.Choice<CentreLawKind>("kind", CentreLawKind::kNone,
                                     {{"none", CentreLawKind::kNone},
                                      {"constant", CentreLawKind::kConstant},
                                      {"sinusoidal", CentreLawKind::kSinusoidal},
                                      {"waypoints", CentreLawKind::kWaypoints}});
  law.force_N = f.Vector("force_N", law.force_N);
  law.amplitude_N = f.Double("amplitude_N", law.amplitude_N, -kBig, kBig);
  law.length_m = f.Double("length_m", law.length_m, 0.0, kBig, true);
  law.waypoint_gain_Npm = f.Double("gain_Npm", law.waypoint_gain_Npm, 0.0, kBig, true);
  law.max_force_N = f.Double("max_force_N", law.max_force_N, 0.0, kBig, true);
  law.waypoint_tolerance_m = f.Double("tolerance_m", law.waypoint_tolerance_m, 0.0, kBig, true);
  const YAML::Node wps = f.Checked(YAML::Node(), [&] { return f.Sequence("waypoints_m"); });
  if (wps) {
    for (size_t i = 0; i < wps.size(); ++i) {
      law.waypoints_m.push_back(f.Checked(Vec2(Vec2::Zero()), [&] {
        return f.CheckVector(wps[i], f.Key("waypoints_m") + "[" + std::to_string(i) + "]");
      }));
    }
    if (law.waypoints_m.size() > 256) f.Error(wps, f.Key("waypoints_m"), "at most 256 waypoints");
  }
  if (law.kind == CentreLawKind::kWaypoints && !wps) {
    f.Require("waypoints_m", "the waypoints law needs at least one waypoint");
  } else if (law.kind == CentreLawKind::kWaypoints && law.waypoints_m.empty()) {
    f.Error(wps, f.Key("waypoints_m"), "the waypoints law needs at least one waypoint");
  }
  f.Finish();
}

void ParseCentre(Fields f, Scenario& s) {
  s.centre_initial.p_m = f.Vector("position_m", s.centre_initial.p_m);
  s.centre_initial.v_mps = f.Vector("velocity_mps", s.centre_initial.v_mps);
  ParseLaw(f.Sub("law"), s.navigation.centre_law);
  f.Finish();
}

void ParseObstacles(Fields& top, Scenario& s) {
  const YAML::Node list = top.Sequence("obstacles");
  if (!list) return;
  if (list.size() > static_cast<size_t>(kMaxObstacles)) {
    top.Fail(list, "obstacles", "at most " + std::to_string(kMaxObstacles) + " obstacles");
  }
  std::set<int> ids;
  for (size_t i = 0; i < list.size(); ++i)
    Part(top.diag(), [&] {
      const size_t errors_before = top.diag().Count();
      Fields f(list[i], "obstacles[" + std::to_string(i) + "]", top.diag());
      Obstacle o;
      // Ids count from 1 by default, as the robots' do.
      o.id = f.Int("id", static_cast<int>(i) + 1, 0, 1 << 30);
      if (!ids.insert(o.id).second)
        f.Error(f.node()["id"], f.Key("id"), "duplicate obstacle id " + std::to_string(o.id));
      const size_t errors_before_shape = top.diag().Count();
      o.shape = f.Choice<ObstacleShape>(
          "shape", ObstacleShape::kRectangle,
          {{"rectangle", ObstacleShape::kRectangle}, {"circle", ObstacleShape::kCircle}});
      f.Require("centre_m", "missing (the obstacle's centre)");
      o.centre_m = f.Vector("centre_m", o.centre_m);
      if (top.diag().Count() != errors_before_shape) {
        // An unknown shape: its size keys are not reported as well.
        f.Take("half_extent_m");
        f.Take("radius_m");
      }
      if (o.shape == ObstacleShape::kRectangle) {
        o.half_extent_m = f.Vector("half_extent_m", o.half_extent_m);
        if (o.half_extent_m.minCoeff() <= 0.0) {
          f.Error(f.node()["half_extent_m"], f.Key("half_extent_m"), "half sides must be > 0");
        }
      } else {
        o.radius_m = f.Double("radius_m", o.radius_m, 0.0, kBig, true);
      }
      o.influence_m = f.Double("influence_m", o.influence_m, 0.0, kBig, true);
      f.Finish();
      // An obstacle with an error is left out: the robots' start checks would
      // otherwise measure against its fallback values.
      if (top.diag().Count() == errors_before) s.navigation.obstacles.push_back(o);
    });
}

/// Returns false if a robot had an error (the roster is then incomplete).
bool ParseRobots(Fields& top, Scenario& s) {
  const YAML::Node list = top.Sequence("robots");
  if (!list || list.size() == 0) top.Fail(top.node(), "robots", "missing: a scenario needs robots");
  if (list.size() > static_cast<size_t>(kMaxRobots)) {
    top.Fail(list, "robots", "at most " + std::to_string(kMaxRobots) + " robots");
  }
  std::set<int> ids;
  std::vector<RobotSpec> in_file_order;
  for (size_t i = 0; i < list.size(); ++i)
    Part(top.diag(), [&] {
      const size_t errors_before = top.diag().Count();
      Fields f(list[i], "robots[" + std::to_string(i) + "]", top.diag());
      RobotSpec r;
      r.id = f.Int("id", static_cast<int>(i) + 1, 0, kMaxRobotId);
      if (!ids.insert(r.id).second)
        f.Error(f.node()["id"] ? f.node()["id"] : f.node(), f.Key("id"),
                "duplicate robot id " + std::to_string(r.id));
      f.Require("position_m", "missing (initial position)");
      r.position_m = f.Vector("position_m", r.position_m);
      r.heading_rad = f.Double("heading_rad", r.heading_rad, -10.0, 10.0);
      if (top.diag().Count() != errors_before) {
        f.Finish();
        return;  // the start checks below would measure fallback values
      }
      // Singular starts (docs/scenarios.md, "Singular starts"): the
      // avoidance field of Eq. 5 grows as 1/r^3 towards an obstacle's boundary
      // and is clamped at avoidance.min_distance_m, its normal is undefined at
      // a circle's centre; the repulsion of Eq. 3 is singular where two agents
      // coincide.
      const double min_clearance_m = s.navigation.avoidance.min_distance_m;
      for (const Obstacle& o : s.navigation.obstacles) {
        const double d = DistanceToBoundary(o, r.position_m).distance_m;
        if (d < 0.0) {
          f.Error(
              f.node()["position_m"], f.Key("position_m"),
              "robot " + std::to_string(r.id) + " starts inside obstacle " + std::to_string(o.id));
        }
        if (d < min_clearance_m) {
          std::ostringstream problem;
          problem << "robot " << r.id << " starts " << d << " m from the boundary of obstacle "
                  << o.id << " (at least avoidance.min_distance_m = " << min_clearance_m
                  << " m: the avoidance field is singular on the boundary)";
          f.Error(f.node()["position_m"], f.Key("position_m"), problem.str());
        }
      }
      for (size_t j = 0; j < in_file_order.size(); ++j) {
        const double d = (r.position_m - in_file_order[j].position_m).norm();
        if (d < kMinStartSeparation_m) {
          std::ostringstream problem;
          problem << "robot " << r.id << " starts " << d << " m from robot " << in_file_order[j].id
                  << " (robots[" << j << "]; at least " << kMinStartSeparation_m
                  << " m apart: the repulsion between two agents is singular where they coincide)";
          f.Error(f.node()["position_m"], f.Key("position_m"), problem.str());
        }
      }
      f.Finish();
      if (top.diag().Count() != errors_before) return;  // left out of the roster
      in_file_order.push_back(r);
      s.robots.push_back(r);
    });
  if (s.robots.size() != list.size()) return false;
  const size_t min_robots = s.kind == ScenarioKind::kTracking ? 1 : 2;
  if (s.robots.size() < min_robots) {
    top.Fail(list, "robots",
             "too few robots: " + std::to_string(s.robots.size()) + " (a " + KindName(s.kind) +
                 " scenario needs at least " + std::to_string(min_robots) + ")");
  }
  std::sort(s.robots.begin(), s.robots.end(),
            [](const RobotSpec& a, const RobotSpec& b) { return a.id < b.id; });
  return true;
}

/// `roster_valid`: every robot parsed, so a fault's robot can be looked up.
void ParseFaults(Fields& top, Scenario& s, bool roster_valid) {
  const YAML::Node list = top.Sequence("faults");
  if (!list) return;
  for (size_t i = 0; i < list.size(); ++i)
    Part(top.diag(), [&] {
      Fields f(list[i], "faults[" + std::to_string(i) + "]", top.diag());
      FaultSpec fault;
      const size_t errors_before = top.diag().Count();
      f.Require("robot_id", "missing");
      fault.robot_id = f.Int("robot_id", 0, 0, kMaxRobotId);
      const bool known = std::any_of(s.robots.begin(), s.robots.end(),
                                     [&](const RobotSpec& r) { return r.id == fault.robot_id; });
      if (!known && roster_valid && top.diag().Count() == errors_before)
        f.Error(f.node()["robot_id"], f.Key("robot_id"),
                "no robot with id " + std::to_string(fault.robot_id));
      fault.time_s = f.Double("time_s", 0.0, 0.0, s.duration_s);
      fault.kind = f.Choice<FaultKind>("kind", FaultKind::kLeave, {{"leave", FaultKind::kLeave}});
      f.Finish();
      s.faults.push_back(fault);
    });
}

void ParseActuator(Fields f, ActuatorParams& a) {
  a.kind = f.Choice<ActuatorKind>("kind", a.kind,
                                  {{"unlimited", ActuatorKind::kUnlimited},
                                   {"torque_limit", ActuatorKind::kTorqueLimit},
                                   {"dc_motor", ActuatorKind::kDcMotor}});
  a.max_torque_Nm = f.Double("max_torque_Nm", a.max_torque_Nm, 0.0, kBig, true);
  a.stall_torque_Nm = f.Double("stall_torque_Nm", a.stall_torque_Nm, 0.0, kBig, true);
  a.no_load_speed_radps = f.Double("no_load_speed_radps", a.no_load_speed_radps, 0.0, kBig, true);
  f.Finish();
}

/// The physical keys of a robot (robot and robot.plant), over the values in `r`.
void ParseRobotBody(Fields& f, RobotParams& r) {
  r.mass_kg = f.Double("mass_kg", r.mass_kg, 0.0, kBig, true);
  r.inertia_kgm2 = f.Double("inertia_kgm2", r.inertia_kgm2, 0.0, kBig, true);
  r.wheel_radius_m = f.Double("wheel_radius_m", r.wheel_radius_m, 0.0, kBig, true);
  r.half_axle_m = f.Double("half_axle_m", r.half_axle_m, 0.0, kBig, true);
  r.max_speed_mps = f.Double("max_speed_mps", r.max_speed_mps, 0.0, kBig, true);
  r.max_turn_rate_radps = f.Double("max_turn_rate_radps", r.max_turn_rate_radps, 0.0, kBig, true);
  ParseActuator(f.Sub("actuator"), r.actuator);
}

void ParseRobotParams(Fields f, Scenario& s) {
  // robot.preset first: the other keys override single values of it.
  if (f.Has("preset")) {
    const YAML::Node v = f.node()["preset"];
    const std::string name = f.String("preset", "");
    const std::optional<RobotPreset> preset = FindRobotPreset(name);
    if (!preset) {
      f.Error(v, f.Key("preset"),
              "unknown robot preset " + name + " (expected one of " + RobotPresetNames() + ")");
    } else {
      s.robot = preset->robot;
      s.contacts.footprint_radius_m = preset->footprint_radius_m;
    }
  }
  ParseRobotBody(f, s.robot);
  s.robot_substeps = f.Int("substeps", s.robot_substeps, 1, 1000);
  // The body: a disc of this radius (default: the preset's, else the plant's half axle).
  s.contacts.footprint_radius_m =
      f.Double("footprint_radius_m", s.contacts.footprint_radius_m, 0.0, kBig, true);
  // robot.plant: the world's robots where they differ from the on-board model.
  if (f.Has("plant")) {
    Fields plant = f.Sub("plant");
    RobotParams p = s.robot;
    ParseRobotBody(plant, p);
    plant.Finish();
    s.plant = p;
  }
  f.Finish();
}

/// The top-level `contacts` key: what a contact between bodies does.
void ParseContacts(Fields& top, Scenario& s) {
  if (top.Has("contacts") && s.kind == ScenarioKind::kNavigation) {
    top.Error(top.node()["contacts"], "contacts",
              "navigation runs have no robot bodies (point-mass agents); contacts are measured in "
              "tracking and integrated runs");
  }
  s.contacts.policy = top.Choice<ContactPolicy>(
      "contacts", s.contacts.policy,
      {{"record", ContactPolicy::kRecord}, {"fail", ContactPolicy::kFail}});
}

/// The `safety` section: the barrier-certificate layer on the navigation
/// agents (docs/safety.md). Needs the robots, their footprint and the law.
void ParseSafety(Fields f, Scenario& s) {
  SafetyParams& c = s.navigation.safety;
  c.barrier = f.Bool("barrier", c.barrier);
  c.gamma_per_s = f.Double("gamma_per_s", c.gamma_per_s, 0.0, 1e3, true);
  c.margin_m = f.Double("margin_m", c.margin_m, 0.0, 1e3);
  c.radius_m = s.FootprintRadius();
  if (c.barrier && s.kind != ScenarioKind::kIntegrated) {
    f.Fail(f.node()["barrier"], f.Key("barrier"),
           "acts on the navigation agents of integrated runs (kind: integrated)");
  }
  if (c.barrier && s.navigation_law.name != kPaperLawName) {
    f.Fail(f.node()["barrier"], f.Key("barrier"),
           "needs navigation.law paper (another law steps its own agent)");
  }
  if (c.barrier && s.robots.size() > static_cast<size_t>(kMaxSafetyTeam)) {
    f.Fail(f.node()["barrier"], f.Key("barrier"),
           "supports teams of up to " + std::to_string(kMaxSafetyTeam) + " robots");
  }
  f.Finish();
}

void ParseDisturbance(Fields f, DisturbanceParams& d) {
  d.kind = f.Choice<DisturbanceKind>("kind", d.kind,
                                     {{"none", DisturbanceKind::kNone},
                                      {"constant", DisturbanceKind::kConstant},
                                      {"sinusoidal", DisturbanceKind::kSinusoidal},
                                      {"random", DisturbanceKind::kRandom}});
  d.amplitude_Nm = f.Vector("amplitude_Nm", d.amplitude_Nm);
  d.frequency_hz = f.Double("frequency_hz", d.frequency_hz, 0.0, kBig, true);
  d.seed = static_cast<std::uint64_t>(f.Int("seed", 0, 0, 1 << 30));
  f.Finish();
}

/// The sliding-mode keys of `tracking` are refused with another controller
/// (they would be ignored); its own keys go under tracking.params.
void RefuseSlidingModeKeys(const Fields& f, const std::string& controller) {
  for (const auto& kv : f.node()) {
    if (!kv.first.IsScalar()) continue;
    const std::string name = kv.first.Scalar();
    if (name == "controller" || name == "params") continue;
    f.Error(kv.first, f.Key(name),
            "a gain of the sliding_mode controller, but tracking.controller is " + controller +
                " (its parameters go under tracking.params)");
  }
}

void ParseTracking(Fields f, TrackingParams& t, double sample_time_s) {
  t.k0 = f.Double("k0", t.k0, 0.0, kBig, true);
  t.k1_per_s = f.Double("k1_per_s", t.k1_per_s, 0.0, kBig, true);
  t.k2_per_s = f.Double("k2_per_s", t.k2_per_s, 0.0, kBig, true);
  t.k3_position_per_s = f.Double("k3_position_per_s", t.k3_position_per_s, 0.0, kBig, true);
  t.k3_heading_per_s = f.Double("k3_heading_per_s", t.k3_heading_per_s, 0.0, kBig, true);
  t.p_diag = f.Vector("p_diag", t.p_diag);
  t.q_diag = f.Vector("q_diag", t.q_diag);
  if (t.p_diag.minCoeff() <= 0.0)
    f.Error(f.node()["p_diag"], f.Key("p_diag"), "P must be positive definite");
  if (t.q_diag.minCoeff() <= 0.0)
    f.Error(f.node()["q_diag"], f.Key("q_diag"), "Q must be positive definite");
  t.rho_deadband_m = f.Double("rho_deadband_m", t.rho_deadband_m, 0.0, kBig, true);
  t.phi_deadband_rad = f.Double("phi_deadband_rad", t.phi_deadband_rad, 0.0, 3.2, true);
  t.origin_m = f.Vector("origin_m", t.origin_m);
  t.min_rho_m = f.Double("min_rho_m", t.min_rho_m, 0.0, kBig, true);
  t.limit_k0 = f.Bool("limit_k0", t.limit_k0);
  t.min_coupling = f.Double("min_coupling", t.min_coupling, 0.0, 1.0, true);
  t.heading_mode_stops = f.Bool("heading_mode_stops", t.heading_mode_stops);
  t.latch_direction_when_stationary =
      f.Bool("latch_direction_when_stationary", t.latch_direction_when_stationary);
  t.direction_hysteresis = f.Double("direction_hysteresis", t.direction_hysteresis, 0.0, 1.0);
  t.direction_from_travel = f.Bool("direction_from_travel", t.direction_from_travel);
  t.min_travel_speed_mps = f.Double("min_travel_speed_mps", t.min_travel_speed_mps, 0.0, kBig);
  t.boundary_layer = f.Vector("boundary_layer", t.boundary_layer);
  if (t.boundary_layer.minCoeff() < 0.0)
    f.Error(f.node()["boundary_layer"], f.Key("boundary_layer"), "widths must be >= 0");
  const double dwell_s = f.Double("mode_dwell_s", 0.0, 0.0, 1e4);
  t.mode_dwell_samples =
      static_cast<int>(std::min<long long>(std::llround(dwell_s / sample_time_s), 1000000000));
  f.Finish();
}

/// One value of a law parameter, checked against its spec.
ParamValue ParseParamValue(const Fields& f, const YAML::Node& v, const std::string& key,
                           const ParamSpec& spec) {
  ParamValue value;
  switch (spec.type) {
    case ParamType::kNumber:
      value.number = f.CheckDouble(v, key, spec.min, spec.max, spec.min_open);
      break;
    case ParamType::kInteger: {
      const double lo = std::max(spec.min, -1e15), hi = std::min(spec.max, 1e15);
      long long x = 0;
      if (!v.IsScalar() || !YAML::convert<long long>::decode(v, x)) {
        f.Fail(v, key, "expected an integer");
      }
      if (x < lo || x > hi || (spec.min_open && x == spec.min)) {
        std::ostringstream range;
        range << "out of range: " << v.Scalar() << " (allowed " << (spec.min_open ? "(" : "[") << lo
              << ", " << hi << "])";
        f.Fail(v, key, range.str());
      }
      value.number = static_cast<double>(x);
      break;
    }
    case ParamType::kBool:
      if (!v.IsScalar() || !YAML::convert<bool>::decode(v, value.flag)) {
        f.Fail(v, key, "expected true or false");
      }
      break;
    case ParamType::kChoice: {
      std::string allowed;
      for (const std::string& c : spec.choices) {
        if (v.IsScalar() && v.Scalar() == c) value.text = c;
        if (!allowed.empty()) allowed += ", ";
        allowed += c;
      }
      if (value.text.empty()) {
        f.Fail(v, key, "expected one of " + allowed + (v.IsScalar() ? ", got " + v.Scalar() : ""));
      }
      break;
    }
    case ParamType::kVector: {
      if (!v.IsSequence() || v.size() != 2) f.Fail(v, key, "expected [x, y]");
      value.vectors.emplace_back(f.CheckDouble(v[0], key + "[0]", spec.min, spec.max),
                                 f.CheckDouble(v[1], key + "[1]", spec.min, spec.max));
      break;
    }
    case ParamType::kVectorList: {
      if (!v.IsSequence()) f.Fail(v, key, "expected a list of [x, y]");
      if (v.size() > spec.max_items) {
        f.Fail(v, key, "at most " + std::to_string(spec.max_items) + " entries");
      }
      for (size_t i = 0; i < v.size(); ++i) {
        const std::string item = key + "[" + std::to_string(i) + "]";
        if (!v[i].IsSequence() || v[i].size() != 2) f.Fail(v[i], item, "expected [x, y]");
        value.vectors.emplace_back(f.CheckDouble(v[i][0], item + "[0]", spec.min, spec.max),
                                   f.CheckDouble(v[i][1], item + "[1]", spec.min, spec.max));
      }
      break;
    }
  }
  return value;
}

/// A law's `params` mapping against its schema: every declared parameter
/// given or defaulted, a required one missing, an unknown one refused.
/// `anchor` positions a missing key when the mapping itself is absent.
LawParams ParseLawParams(Fields& f, const ParamSchema& schema, const YAML::Node& anchor,
                         const std::string& law_what) {
  LawParams params;
  std::string known;
  for (const ParamSpec& spec : schema) {
    if (!known.empty()) known += ", ";
    known += spec.name;
  }
  for (const ParamSpec& spec : schema) {
    const YAML::Node v = f.Take(spec.name);
    if (!v) {
      if (spec.required) {
        const YAML::Node& at = f.node().Mark().line >= 0 ? f.node() : anchor;
        f.Require(spec.name,
                  "missing: " + law_what + " requires it (" + ParamTypeName(spec.type) +
                      (spec.unit.empty() ? "" : " [" + spec.unit + "]") + ": " + spec.doc + ")",
                  at);
      }
      params.Set(spec.name, spec.type, spec.fallback, false);
      continue;
    }
    params.Set(
        spec.name, spec.type,
        f.Checked(spec.fallback, [&] { return ParseParamValue(f, v, f.Key(spec.name), spec); }),
        true);
  }
  f.Finish(" (" + law_what + " takes " + (known.empty() ? "no parameters" : known) + ")");
  return params;
}

/// The law's own check of its params against the roster, reported at the
/// parameter's key.
template <typename Type>
void CheckLawParams(const Fields& params_fields, const YAML::Node& anchor, const Type& type,
                    const LawParams& params, const std::vector<RobotSpec>& robots) {
  if (!type.check) return;
  std::vector<int> roster;
  for (const RobotSpec& r : robots) roster.push_back(r.id);
  try {
    type.check(params, roster);
  } catch (const LawParamError& e) {
    const YAML::Node v = params_fields.node()[e.key()];
    params_fields.Fail(
        v ? v : (params_fields.node().Mark().line >= 0 ? params_fields.node() : anchor),
        params_fields.Key(e.key()), e.what());
  }
}

std::string BaseDir(const std::string& source) {
  return std::filesystem::path(source).parent_path().string();
}

/// `navigation: {law: NAME, params: {...}}`. `roster_valid`: the robots
/// parsed without error, so the law's own check of its params can run.
void ParseNavigationLaw(Fields f, const YAML::Node& root, Scenario& s, bool roster_valid) {
  const YAML::Node law_node = f.Take("law");
  LawChoice& choice = s.navigation_law;
  // A law file's path is relative to the scenario file that names it.
  choice.base_dir = BaseDir(f.diag().FileOf(law_node ? law_node.Mark() : root.Mark()));
  if (law_node) {
    if (!law_node.IsScalar()) f.Fail(law_node, f.Key("law"), "expected a law name");
    choice.name = law_node.Scalar();
  }
  std::shared_ptr<const NavigationLawType> type;
  try {
    type = ResolveNavigationLaw(choice.name, choice.base_dir);
  } catch (const std::exception& e) {
    f.Fail(law_node, f.Key("law"), e.what());
  }
  const YAML::Node anchor = law_node ? law_node : root;
  Fields params = f.Sub("params");
  const size_t errors_before = f.diag().Count();
  choice.params = ParseLawParams(params, type->schema, anchor, "navigation law " + choice.name);
  if (roster_valid && f.diag().Count() == errors_before) {
    CheckLawParams(params, anchor, *type, choice.params, s.robots);
  }
  f.Finish();
  if (choice.name != kPaperLawName && s.kind == ScenarioKind::kTracking) {
    f.Error(law_node, f.Key("law"), "a tracking scenario runs no navigation layer");
  }
  if (choice.name != kPaperLawName) {
    // The paper law's own sections would be ignored by another law.
    for (const char* section : {"formation", "avoidance"}) {
      if (root[section]) {
        f.Error(root[section], section,
                std::string("a section of navigation law paper, but navigation.law is ") +
                    choice.name + " (its parameters go under navigation.params)");
      }
    }
  }
}

/// Throws one error at `at` (for checks outside a Fields).
[[noreturn]] void Throw(const Diagnostics& diag, const YAML::Node& at, const std::string& key,
                        const std::string& problem) {
  throw FieldError{at.Mark(), diag.Where(at.Mark()) + key + ": " + problem};
}

/// `tracking: {controller: NAME, params: {...}}` (the rest of `tracking`
/// is the sliding mode's gains, ParseTracking).
void ParseTrackingController(const YAML::Node& tracking, const YAML::Node& root, Diagnostics& diag,
                             Scenario& s, bool roster_valid) {
  LawChoice& choice = s.tracking_controller;
  choice.base_dir = BaseDir(diag.FileOf(root.Mark()));
  if (!tracking || !tracking.IsMap()) return;  // ParseTracking reports a non-mapping
  const YAML::Node name_node = tracking["controller"];
  if (name_node) {
    if (!name_node.IsScalar()) {
      Throw(diag, name_node, "tracking.controller", "expected a controller name");
    }
    choice.name = name_node.Scalar();
    choice.base_dir = BaseDir(diag.FileOf(name_node.Mark()));
  }
  std::shared_ptr<const TrackingControllerType> type;
  try {
    type = ResolveTrackingController(choice.name, choice.base_dir);
  } catch (const std::exception& e) {
    Throw(diag, name_node, "tracking.controller", e.what());
  }
  const YAML::Node anchor = name_node ? name_node : root;
  const YAML::Node params_node = tracking["params"];
  Fields params(params_node ? params_node : YAML::Node(YAML::NodeType::Map), "tracking.params",
                diag);
  const size_t errors_before = diag.Count();
  choice.params =
      ParseLawParams(params, type->schema, anchor, "tracking controller " + choice.name);
  if (roster_valid && diag.Count() == errors_before) {
    CheckLawParams(params, anchor, *type, choice.params, s.robots);
  }
  if (choice.name != kSlidingModeName && s.kind == ScenarioKind::kNavigation) {
    Throw(diag, name_node, "tracking.controller",
          "a navigation scenario runs no tracking controller");
  }
  if (choice.name != kSlidingModeName) {
    RefuseSlidingModeKeys(Fields(tracking, "tracking", diag), choice.name);
    const YAML::Node governor =
        root["schedule"] ? root["schedule"]["governor_torque_fraction"] : YAML::Node();
    if (s.schedule.governor_torque_fraction > 0.0) {
      Throw(diag, governor, "schedule.governor_torque_fraction",
            "the governed reference runs the sliding_mode controller on its virtual robot; not "
            "with tracking.controller " +
                choice.name);
    }
  }
}

void ParseSchedule(Fields f, Scenario& s) {
  IntegratedSchedule& c = s.schedule;
  const double dt = s.navigation.sample_time_s;
  c.hold_s = f.Double("hold_s", c.hold_s, 0.0, 1e5);
  c.batch_s = f.Double("batch_s", c.batch_s, dt, 1e5);
  c.generation_s = f.Double("generation_s", c.generation_s, dt, c.batch_s);
  c.waypoint_period_s = f.Double("waypoint_period_s", c.waypoint_period_s, dt, c.generation_s);
  c.join = f.Choice<BatchJoin>(
      "join", c.join, {{"paper", BatchJoin::kPaper}, {"continuous", BatchJoin::kContinuous}});
  if (c.join == BatchJoin::kContinuous && c.batch_s < 2.0 * c.generation_s) {
    f.Error(f.node()["join"], f.Key("join"),
            "continuous needs batch_s >= 2 generation_s (the stretched reference may only use "
            "waypoints already generated)");
  }
  c.curve = f.Choice<ReferenceCurve>(
      "curve", c.curve, {{"cubic", ReferenceCurve::kCubic}, {"quintic", ReferenceCurve::kQuintic}});
  if (c.curve != ReferenceCurve::kCubic && c.join != BatchJoin::kContinuous) {
    f.Error(f.node()["curve"], f.Key("curve"), "needs join: continuous");
  }
  c.governor_torque_fraction =
      f.Double("governor_torque_fraction", c.governor_torque_fraction, 0.0, 1.0);
  if (c.governor_torque_fraction > 0.0 && c.join != BatchJoin::kContinuous) {
    f.Error(f.node()["governor_torque_fraction"], f.Key("governor_torque_fraction"),
            "needs join: continuous");
  }
  const ScheduleSteps st = ToSteps(c, dt);
  // Only present keys are range-checked above, so a default can still be
  // shorter than a sample (waypoint_period_s = 0.1 s with sample_time_s =
  // 0.5 s): every period must be at least one sample, whatever the kind.
  const std::pair<const char*, long long> periods[] = {
      {"batch_s", st.batch}, {"generation_s", st.generation}, {"waypoint_period_s", st.waypoint}};
  for (const auto& [name, steps] : periods) {
    if (steps < 1) {
      std::ostringstream problem;
      problem << "shorter than one sample (sample_time_s = " << dt
              << " s); set it to a multiple of sample_time_s";
      f.Error(f.Has(name) ? f.node()[name] : f.node(), f.Key(name), problem.str());
    }
  }
  // The ratios of the periods need every period at least one sample long.
  if (st.batch >= 1 && st.generation >= 1 && st.waypoint >= 1) {
    if (st.generation / st.waypoint > kMaxWaypointsPerBatch) {
      f.Error(f.node(), f.Key("waypoint_period_s"),
              "more than " + std::to_string(kMaxWaypointsPerBatch) + " waypoints per batch");
    }
    if (st.generation % st.waypoint != 0) {
      f.Error(f.node(), f.Key("generation_s"), "must be a whole number of waypoint periods");
    }
  }
  f.Finish();
}

void ParseReference(Fields f, UnicycleReferenceSpec& r) {
  const Vec2 p = f.Vector("position_m", Vec2(r.start.x_m, r.start.y_m));
  r.start.x_m = p.x();
  r.start.y_m = p.y();
  r.start.theta_rad = f.Double("heading_rad", r.start.theta_rad, -10.0, 10.0);
  r.v_mps = f.Double("v_mps", r.v_mps, -kBig, kBig);
  r.omega_radps = f.Double("omega_radps", r.omega_radps, -kBig, kBig);
  r.stop_time_s = f.Double("stop_time_s", r.stop_time_s, 0.0, 1e9);
  f.Finish();
}

void ParseRadio(Fields f, RadioParams& r) {
  r.enabled = true;  // the section's presence turns the channel on
  const YAML::Node range = f.node()["range_m"];
  double x = 0.0;
  if (range && range.IsScalar() &&
      (range.Scalar() == "inf" ||
       (YAML::convert<double>::decode(range, x) && std::isinf(x) && x > 0.0))) {
    f.Take("range_m");  // unlimited, the default
  } else {
    r.range_m = f.Double("range_m", r.range_m, 0.0, kBig);
  }
  r.loss_probability = f.Double("loss_probability", r.loss_probability, 0.0, 1.0);
  r.latency_samples = f.Int("latency_samples", r.latency_samples, 0, 10000);
  r.seed = static_cast<std::uint64_t>(f.Int("seed", 0, 0, 2147483647));
  r.peer_timeout_s = f.Double("peer_timeout_s", r.peer_timeout_s, 0.0, 1e5, true);
  f.Finish();
}

/// The `network` section: how the robots exchange their states.
void ParseNetwork(Fields f, NetworkSpec& n) {
  n.exchange = f.Choice<ExchangeMode>("exchange", n.exchange,
                                      {{ExchangeName(ExchangeMode::kDirect), ExchangeMode::kDirect},
                                       {ExchangeName(ExchangeMode::kRelay), ExchangeMode::kRelay}});
  if (f.Has("radio")) ParseRadio(f.Sub("radio"), n.radio);
  f.Finish();
}

}  // namespace

const char* ExchangeName(ExchangeMode mode) {
  switch (mode) {
    case ExchangeMode::kDirect:
      return "direct";
    case ExchangeMode::kRelay:
      return "relay";
  }
  return "?";
}

ExchangeMode ExchangeFromName(const std::string& name) {
  for (ExchangeMode m : {ExchangeMode::kDirect, ExchangeMode::kRelay}) {
    if (name == ExchangeName(m)) return m;
  }
  throw ScenarioError("exchange: expected direct or relay, got " + name);
}

void ApplyExchange(Scenario& scenario, const std::string& exchange, bool realtime) {
  if (!exchange.empty()) scenario.network.exchange = ExchangeFromName(exchange);
  if (realtime && scenario.network.exchange == ExchangeMode::kRelay) {
    throw ScenarioError(
        "--realtime with exchange relay: the world relays the states of step k-1 in tick k, a "
        "lockstep exchange; run relay in lockstep (with --pace for wall-clock pacing) or "
        "--realtime with --exchange direct");
  }
  if (scenario.network.radio.enabled && scenario.network.exchange != ExchangeMode::kRelay) {
    throw ScenarioError(
        "network.radio: the nodes apply the simulated radio to the states the world relays; run "
        "it with exchange relay (--exchange relay), or in formation_sim");
  }
}

namespace {

/// A team whose coupling through the exchange, held over a sample, is
/// beyond what the sampled model can bring to rest
/// (docs/model.md#the-held-exchange): refused before anything runs, with the
/// largest sample time that would be accepted.
void CheckHeldExchange(const Fields& top, const YAML::Node& root, const Scenario& s) {
  if (s.kind == ScenarioKind::kTracking) return;  // no navigation layer
  const int n = static_cast<int>(s.robots.size());
  const double number = HeldExchangeNumber(s.navigation, n);
  if (!(number > kMaxHeldExchangeNumber)) return;
  const FormationParams& f = s.navigation.formation;
  const double q = s.navigation.agent.charge_C;
  const double r = EquilibriumRadius(f, q, n);
  const double damping = s.navigation.agent.damping_Nspm + s.navigation.agent.extra_damping_Nspm;
  std::ostringstream problem;
  problem << "too long for this team: the regular " << n << "-gon of r* = " << r
          << " m has neighbours " << 2.0 * r * std::sin(std::numbers::pi / n)
          << " m apart, where Eq. 3 couples each robot to its peers with K_c = "
          << ExchangeCouplingStiffness(f, q, n)
          << " N/m; the peers' positions are held over a sample, and K_c dt / (B + k_d) = "
          << number << " is beyond " << kMaxHeldExchangeNumber
          << " (docs/model.md#the-held-exchange): the team would oscillate or diverge at any "
             "substeps";
  if (damping > 0.0) {
    problem << "; sample_time_s <= "
            << kMaxHeldExchangeNumber * damping / ExchangeCouplingStiffness(f, q, n)
            << " s is accepted";
  }
  const YAML::Node at = root["sample_time_s"] ? root["sample_time_s"] : root["robots"];
  top.Fail(at, "sample_time_s", problem.str());
}

}  // namespace

const char* KindName(ScenarioKind kind) {
  switch (kind) {
    case ScenarioKind::kNavigation:
      return "navigation";
    case ScenarioKind::kTracking:
      return "tracking";
    case ScenarioKind::kIntegrated:
      return "integrated";
  }
  return "?";
}

void CheckYamlStructure(const std::string& yaml_text, const std::string& source) {
  try {
    std::istringstream in(yaml_text);
    YAML::Parser parser(in);
    DuplicateKeyCheck check(source);
    if (!parser.HandleNextDocument(check)) return;
    struct SecondDocument : DuplicateKeyCheck {
      using DuplicateKeyCheck::DuplicateKeyCheck;
      void OnDocumentStart(const YAML::Mark& mark) override { throw mark; }
    } second(source);
    try {
      parser.HandleNextDocument(second);
    } catch (const YAML::Mark& mark) {
      throw ScenarioError(Where(source, mark) +
                          "a second YAML document (a file holds one; the rest would be ignored)");
    }
  } catch (const YAML::Exception& e) {
    throw ScenarioError(Where(source, e.mark) + e.msg);
  }
}

namespace {

/// Files one `extends:` chain may hold (a longer chain is refused).
constexpr int kMaxExtendsDepth = 16;

std::string ReadTextFile(const std::filesystem::path& path, bool& ok) {
  std::ifstream in(path);
  ok = static_cast<bool>(in);
  std::ostringstream text;
  if (ok) text << in.rdbuf();
  return text.str();
}

/// `over` with the keys of `base` it does not have, mappings merged key by
/// key (base's order first, then over's new keys); lists and scalars of
/// `over` replace base's. The nodes keep their marks (Diagnostics::Where).
YAML::Node Merge(const YAML::Node& base, YAML::Node over) {
  if (!base.IsMap() || !over.IsMap()) return over;
  std::vector<std::pair<YAML::Node, YAML::Node>> own;
  for (const auto& kv : over) own.emplace_back(kv.first, kv.second);
  std::vector<bool> taken(own.size(), false);
  std::vector<std::pair<YAML::Node, YAML::Node>> merged;
  for (const auto& kv : base) {
    size_t i = 0;
    while (i < own.size() && !(kv.first.IsScalar() && own[i].first.IsScalar() &&
                               own[i].first.Scalar() == kv.first.Scalar())) {
      ++i;
    }
    if (i < own.size()) {
      taken[i] = true;
      merged.emplace_back(own[i].first, Merge(kv.second, own[i].second));
    } else {
      merged.emplace_back(kv.first, kv.second);
    }
  }
  for (size_t i = 0; i < own.size(); ++i) {
    if (!taken[i]) merged.push_back(own[i]);
  }
  for (const auto& kv : own) over.remove(kv.first);
  for (const auto& kv : merged) over.force_insert(kv.first, kv.second);
  return over;
}

/// The files of an extends chain, from the top: canonical paths (to find a
/// cycle) and the paths as named (for messages).
struct Chain {
  std::vector<std::string> canonical, named;
};

/// One scenario file and, through its `extends:`, the files below it,
/// merged. `chain`: this file and the files that include it.
YAML::Node LoadLayer(const std::string& text, const std::string& source, Diagnostics& diag,
                     Chain& chain) {
  CheckYamlStructure(text, source);
  const int lines = static_cast<int>(std::count(text.begin(), text.end(), '\n')) + 1;
  const int pad = diag.AddFile(source, lines);
  YAML::Node root;
  try {
    root = YAML::Load(std::string(static_cast<size_t>(pad), '\n') + text);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(diag.Where(e.mark) + e.msg);
  }
  if (!root || root.IsNull()) throw ScenarioError(source + ": empty scenario file");
  if (!root.IsMap() || !root["extends"]) return root;
  const YAML::Node ext = root["extends"];
  if (!ext.IsScalar() || ext.Scalar().empty()) {
    Throw(diag, ext, "extends", "expected the path of a scenario file");
  }
  namespace fs = std::filesystem;
  const fs::path base_path =
      (fs::path(ext.Scalar()).is_absolute() ? fs::path(ext.Scalar())
                                            : fs::path(source).parent_path() / ext.Scalar())
          .lexically_normal();
  std::error_code ec;
  const std::string canonical = fs::weakly_canonical(base_path, ec).string();
  const auto seen = std::find(chain.canonical.begin(), chain.canonical.end(), canonical);
  if (seen != chain.canonical.end()) {
    std::string cycle;
    for (size_t i = static_cast<size_t>(seen - chain.canonical.begin()); i < chain.named.size();
         ++i)
      cycle += chain.named[i] + " -> ";
    Throw(diag, ext, "extends", "a cycle: " + cycle + base_path.string());
  }
  if (static_cast<int>(chain.canonical.size()) >= kMaxExtendsDepth) {
    Throw(diag, ext, "extends",
          "more than " + std::to_string(kMaxExtendsDepth) + " files in one extends chain");
  }
  // A regular file only: a device (/dev/zero, /dev/stdin) would never end.
  bool ok = fs::is_regular_file(base_path, ec);
  const std::string base_text = ok ? ReadTextFile(base_path, ok) : std::string();
  if (!ok) Throw(diag, ext, "extends", "cannot open scenario file " + base_path.string());
  chain.canonical.push_back(canonical);
  chain.named.push_back(base_path.string());
  YAML::Node base = LoadLayer(base_text, base_path.string(), diag, chain);
  chain.canonical.pop_back();
  chain.named.pop_back();
  if (!base.IsMap()) Throw(diag, ext, "extends", base_path.string() + " is not a mapping");
  root.remove("extends");
  // A scenario's own: never inherited (the name defaults to the file's stem).
  base.remove("name");
  base.remove("description");
  YAML::Node merged = Merge(base, root);
  // name and description first, where a reader of the merged file looks.
  for (const char* key : {"description", "name"}) {
    for (const auto& kv : merged) {
      if (!kv.first.IsScalar() || kv.first.Scalar() != key) continue;
      const YAML::Node k = kv.first, v = kv.second;
      std::vector<std::pair<YAML::Node, YAML::Node>> rest;
      for (const auto& other : merged) {
        if (!other.first.is(k)) rest.emplace_back(other.first, other.second);
      }
      for (const auto& other : rest) merged.remove(other.first);
      merged.remove(k);
      merged.force_insert(k, v);
      for (const auto& other : rest) merged.force_insert(other.first, other.second);
      break;
    }
  }
  return merged;
}

/// The merged tree of a scenario text (LoadLayer from the top).
YAML::Node LoadMerged(const std::string& text, const std::string& source, Diagnostics& diag) {
  std::error_code ec;
  Chain chain{{std::filesystem::weakly_canonical(source, ec).string()}, {source}};
  try {
    return LoadLayer(text, source, diag, chain);
  } catch (const FieldError& e) {
    throw ScenarioError(e.message);
  }
}

void ParseScenarioTree(const YAML::Node& root, const std::string& source, Diagnostics& diag,
                       Scenario& s) {
  Fields top(root, "", diag);
  s.name = top.String("name", std::filesystem::path(source).stem().string());
  s.description = top.String("description", "");
  s.kind = top.Choice<ScenarioKind>("kind", ScenarioKind::kNavigation,
                                    {{"navigation", ScenarioKind::kNavigation},
                                     {"tracking", ScenarioKind::kTracking},
                                     {"integrated", ScenarioKind::kIntegrated}});
  s.duration_s = top.Double("duration_s", s.duration_s, 0.0, 1e5, true);
  s.navigation.sample_time_s =
      top.Double("sample_time_s", s.navigation.sample_time_s, 0.0, 1.0, true);
  s.navigation.substeps = top.Int("substeps", s.navigation.substeps, 1, 1000);
  if (s.duration_s / s.navigation.sample_time_s > 1e8) {
    top.Error(root["duration_s"], "duration_s", "more than 1e8 samples");
  }
  Part(diag, [&] { ParseAgent(top.Sub("agent"), s.navigation.agent); });
  Part(diag, [&] {
    ParseFormation(top.Sub("formation"), s.navigation.formation, s.navigation.repulsion,
                   s.navigation.centre_escape);
  });
  Part(diag, [&] { ParseAvoidance(top.Sub("avoidance"), s.navigation.avoidance); });
  Part(diag, [&] { ParseCentre(top.Sub("centre"), s); });
  Part(diag, [&] { ParseObstacles(top, s); });
  bool roster_valid = false;
  Part(diag, [&] { roster_valid = ParseRobots(top, s); });
  // The checks that combine sections read valid values only.
  if (roster_valid && diag.Count() == 0) Part(diag, [&] { CheckHeldExchange(top, root, s); });
  Part(diag, [&] { ParseFaults(top, s, roster_valid); });
  Part(diag, [&] { ParseRobotParams(top.Sub("robot"), s); });
  Part(diag, [&] { ParseContacts(top, s); });
  Part(diag, [&] { ParseDisturbance(top.Sub("disturbance"), s.disturbance); });
  Part(diag, [&] {
    // controller and params are the law's; the other keys the sliding mode's.
    Fields tracking = top.Sub("tracking");
    tracking.Take("controller");
    tracking.Take("params");
    ParseTracking(tracking, s.tracking, s.navigation.sample_time_s);
  });
  Part(diag, [&] { ParseSchedule(top.Sub("schedule"), s); });
  Part(diag, [&] { ParseNavigationLaw(top.Sub("navigation"), root, s, roster_valid); });
  Part(diag, [&] { ParseSafety(top.Sub("safety"), s); });
  Part(diag, [&] { ParseTrackingController(root["tracking"], root, diag, s, roster_valid); });
  Part(diag, [&] { ParseReference(top.Sub("reference"), s.reference); });
  Part(diag, [&] {
    Fields out = top.Sub("output");
    s.output.every_n_steps = out.Int("every_n_steps", s.output.every_n_steps, 1, 1 << 30);
    s.output.plots = out.Bool("plots", s.output.plots);
    out.Finish();
  });
  Part(diag, [&] { ParseNetwork(top.Sub("network"), s.network); });
  top.Finish();
}

}  // namespace

Scenario ParseScenario(const std::string& yaml_text, const std::string& source) {
  RegisterPluginResolver();
  Diagnostics diag;
  const YAML::Node root = LoadMerged(yaml_text, source, diag);
  Scenario s;
  Part(diag, [&] { ParseScenarioTree(root, source, diag, s); });
  diag.ThrowIfAny();
  return s;
}

Scenario LoadScenario(const std::string& path) {
  bool ok = false;
  const std::string text = ReadTextFile(path, ok);
  if (!ok) throw ScenarioError(path + ": cannot open scenario file");
  return ParseScenario(text, path);
}

bool ScenarioExtends(const std::string& path) {
  bool ok = false;
  const std::string text = ReadTextFile(path, ok);
  if (!ok) return false;
  try {
    const YAML::Node root = YAML::Load(text);
    return root.IsMap() && static_cast<bool>(root["extends"]);
  } catch (const YAML::Exception&) {
    return false;
  }
}

std::string MergedScenarioText(const std::string& path) {
  bool ok = false;
  const std::string text = ReadTextFile(path, ok);
  if (!ok) throw ScenarioError(path + ": cannot open scenario file");
  Diagnostics diag;
  YAML::Emitter out;
  out << LoadMerged(text, path, diag);
  return std::string(out.c_str()) + "\n";
}

}  // namespace formation::io
