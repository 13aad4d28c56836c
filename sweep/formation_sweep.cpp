// formation_sweep: runs the single-process simulator core over a grid, or
// seeded random samples, of scenario parameters (numbers as ranges, any
// value, enums and strings included, as a list) addressed by their YAML key
// path, on all cores, and writes one CSV row per run (plus a heat
// map for two-parameter grids). See --help and docs/benchmarks.md.
//
// Each run edits the parsed YAML of the scenario and re-parses it with
// io::ParseScenario, so every value goes through the scenario validation
// (an out-of-range gain is reported, not simulated). Runs are independent
// and deterministic: the same command gives the same CSV whatever --jobs.
//
// --shard K/N runs the runs r with r mod N = K - 1 (the points are those of
// the whole sweep, random ones drawn from the seed as without --shard);
// `formation_sweep merge OUT DIR...` joins the N outputs into the results.csv
// and heat map of the unsharded run. Each output directory has sweep.json,
// which names the sweep (scenario text hash, keys, ranges, seed, --set) and
// the shard, so that merge can refuse shards of different sweeps.
#include <yaml-cpp/yaml.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ensemble.hpp"
#include "formation/contacts.hpp"
#include "formation/metrics.hpp"
#include "formation/team.hpp"
#include "formation_io/command_line.hpp"
#include "formation_io/printable.hpp"
#include "formation_io/run_directory.hpp"
#include "formation_io/scenario_file.hpp"

namespace {

namespace fs = std::filesystem;
using namespace formation;

/// A usage error: printed as "formation_sweep: ..." with exit code 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// ---------------------------------------------------------------------------
// Key paths: "formation.k_sk", "centre.law.force_N[0]", "robots[2].position_m[1]".
// ---------------------------------------------------------------------------

struct PathPart {
  std::string key;  ///< map key (empty for a pure index)
  int index = -1;   ///< sequence index after the key, or -1
};

std::vector<PathPart> ParsePath(const std::string& path) {
  std::vector<PathPart> parts;
  std::stringstream in(path);
  std::string piece;
  while (std::getline(in, piece, '.')) {
    if (piece.empty()) throw UsageError("bad key path '" + path + "': empty component");
    std::string key = piece;
    std::vector<int> indices;
    const size_t bracket = piece.find('[');
    if (bracket != std::string::npos) {
      key = piece.substr(0, bracket);
      size_t pos = bracket;
      while (pos < piece.size()) {
        const size_t close = piece.find(']', pos);
        if (piece[pos] != '[' || close == std::string::npos) {
          throw UsageError("bad key path '" + path + "': expected KEY[INDEX]");
        }
        const std::string digits = piece.substr(pos + 1, close - pos - 1);
        if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) {
          throw UsageError("bad key path '" + path + "': index '" + digits + "' is not a number");
        }
        indices.push_back(std::stoi(digits));
        pos = close + 1;
      }
    }
    if (key.empty() && parts.empty()) throw UsageError("bad key path '" + path + "'");
    if (indices.empty()) {
      parts.push_back({key, -1});
    } else {
      parts.push_back({key, indices[0]});
      for (size_t i = 1; i < indices.size(); ++i) parts.push_back({"", indices[i]});
    }
  }
  if (parts.empty()) throw UsageError("empty key path");
  return parts;
}

std::string FormatNumber(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

/// Sets the scalar at `path` in `root` to `text` (creating missing
/// mappings). Throws UsageError when the path runs through something that is
/// not a mapping or a long enough list, or ends on a mapping or a list; a
/// number (`numeric`) may only replace a number (or "auto"), a text any
/// scalar (an enum, a string, a boolean; the scenario validation says which
/// are valid).
void SetValue(YAML::Node root, const std::string& path, const std::string& text, bool numeric) {
  const std::vector<PathPart> parts = ParsePath(path);
  YAML::Node node = root;
  for (size_t i = 0; i < parts.size(); ++i) {
    const PathPart& p = parts[i];
    const bool last = i + 1 == parts.size();
    if (!p.key.empty()) {
      if (!node.IsMap() && !node.IsNull())
        throw UsageError(path + ": '" + p.key + "' is not inside a mapping");
      if (!node[p.key]) {
        if (p.index >= 0)
          throw UsageError(path + ": '" + p.key + "' is not in the scenario (a list is needed)");
        node[p.key] = last ? YAML::Node() : YAML::Node(YAML::NodeType::Map);
      }
      YAML::Node child = node[p.key];
      node.reset(child);
    }
    if (p.index >= 0) {
      if (!node.IsSequence() || static_cast<size_t>(p.index) >= node.size()) {
        throw UsageError(path + ": index " + std::to_string(p.index) + " is out of range");
      }
      YAML::Node child = node[static_cast<size_t>(p.index)];
      node.reset(child);
    }
  }
  if (node.IsDefined() && !node.IsNull() && !node.IsScalar()) {
    throw UsageError(path + ": is a " + std::string(node.IsMap() ? "mapping" : "list") +
                     ", not a " + (numeric ? "number" : "single value"));
  }
  if (node.IsScalar() && numeric) {
    double current = 0.0;
    if (!YAML::convert<double>::decode(node, current) && node.Scalar() != "auto") {
      throw UsageError(path + ": is '" + node.Scalar() + "', not a number (give its values as " +
                       path + "=A,B,...)");
    }
  }
  node = text;
}

void SetNumber(YAML::Node root, const std::string& path, double value) {
  SetValue(root, path, FormatNumber(value), true);
}

// ---------------------------------------------------------------------------
// Parameter ranges.
// ---------------------------------------------------------------------------

/// One value of an axis: as written into the scenario, and as the CSV shows it.
struct Cell {
  std::string yaml, csv;
};

struct Axis {
  std::string key;
  double lo = 0, hi = 0, step = 0;  ///< grid range: step > 0; random: step = 0
  std::vector<Cell> values;         ///< grid values (a range's, or the listed ones)
  bool numeric = true;              ///< false: a list of values, any of them not a number
};

double ParseDouble(const std::string& text, const std::string& what) {
  size_t used = 0;
  double x = 0;
  try {
    x = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(x))
    throw UsageError(what + ": '" + text + "' is not a number");
  return x;
}

std::string Csv(double x);

bool IsNumber(const std::string& text) {
  size_t used = 0;
  try {
    const double x = std::stod(text, &used);
    return used == text.size() && std::isfinite(x);
  } catch (const std::exception&) {
    return false;
  }
}

Axis ParseAxis(const std::string& spec, bool grid) {
  const size_t eq = spec.find('=');
  const std::string form = grid ? "KEY=LO:HI:STEP or KEY=A,B,..." : "KEY=LO:HI";
  if (eq == std::string::npos || eq == 0) throw UsageError("'" + spec + "': expected " + form);
  Axis a;
  a.key = spec.substr(0, eq);
  const std::string rest = spec.substr(eq + 1);
  // LO:HI:STEP when the fields are numbers; otherwise a list A,B,... (a
  // value may hold a colon: navigation.law=plugin:PATH:NAME).
  bool range = rest.find(':') != std::string::npos;
  {
    std::stringstream in(rest);
    for (std::string f; std::getline(in, f, ':');) range = range && IsNumber(f);
  }
  if (grid && !range) {
    // A list of values: numbers, enum names, strings, booleans.
    std::stringstream items(rest);
    for (std::string item; std::getline(items, item, ',');) {
      if (item.empty()) throw UsageError("'" + spec + "': an empty value in the list");
      a.values.push_back({item, item});
      a.numeric = a.numeric && IsNumber(item);
    }
    if (a.values.empty() || rest.back() == ',')
      throw UsageError("'" + spec + "': an empty value in the list");
    for (size_t i = 0; i < a.values.size(); ++i) {
      for (size_t j = 0; j < i; ++j) {
        if (a.values[i].yaml == a.values[j].yaml)
          throw UsageError("'" + spec + "': " + a.values[i].yaml + " is listed twice");
      }
    }
    if (a.numeric) {
      for (Cell& c : a.values) c.csv = Csv(ParseDouble(c.yaml, a.key));
    }
    ParsePath(a.key);
    return a;
  }
  std::vector<std::string> fields;
  std::stringstream in(spec.substr(eq + 1));
  std::string f;
  while (std::getline(in, f, ':')) fields.push_back(f);
  if (fields.size() != (grid ? 3u : 2u)) throw UsageError("'" + spec + "': expected " + form);
  a.lo = ParseDouble(fields[0], a.key + " LO");
  a.hi = ParseDouble(fields[1], a.key + " HI");
  if (a.hi < a.lo)
    throw UsageError("'" + spec + "': HI (" + fields[1] + ") is below LO (" + fields[0] + ")");
  if (grid) {
    a.step = ParseDouble(fields[2], a.key + " STEP");
    if (!(a.step > 0)) throw UsageError("'" + spec + "': STEP must be > 0");
    const double n = std::floor((a.hi - a.lo) / a.step + 1e-9) + 1;
    if (n > 100000) throw UsageError("'" + spec + "': more than 100000 values");
    for (int i = 0; i < static_cast<int>(n); ++i) {
      const double x = a.lo + i * a.step;
      a.values.push_back({FormatNumber(x), Csv(x)});
    }
  }
  ParsePath(a.key);  // syntax check now
  return a;
}

// ---------------------------------------------------------------------------
// One run: the simulator core with the simulator's metrics.
// ---------------------------------------------------------------------------

struct Result {
  bool ok = false;
  std::string error;
  double converged_since_s = std::numeric_limits<double>::quiet_NaN();
  double predicted_radius_m = 0, final_mean_radius_m = 0, max_radius_error_m = 0;
  double max_gap_error_deg = 0, min_pair_distance_m = 0, min_obstacle_clearance_m = 0;
  int active_robots = 0;
  double alpha_m = 0;
  bool tracking = false;
  double rms_rho_e_m = 0, rms_phi_e_rad = 0, rms_theta_e_rad = 0, max_rho_e_m = 0;
  double min_robot_distance_m = 0, min_robot_clearance_m = 0;
  /// Robot runs: the bodies' contacts (docs/run_directory.md#contacts)
  int contacts = 0;
  double time_in_contact_s = 0, min_separation_m = 0, min_body_clearance_m = 0;
  std::string
      end_state;  ///< navigation runs: what the team settled into (metrics.json's end_state)
  double delivered_fraction = std::numeric_limits<double>::quiet_NaN();  ///< radio runs
  double wall_s = 0;
};

/// Share of the radio's messages that arrived (NaN without a radio).
double DeliveredFraction(const TeamRadio& radio) {
  if (!radio.enabled()) return std::numeric_limits<double>::quiet_NaN();
  const RadioCounts& c = radio.counts();
  const double delivered = static_cast<double>(RadioCounts::Total(c.delivered));
  const double sent = delivered + static_cast<double>(RadioCounts::Total(c.lost) +
                                                      RadioCounts::Total(c.out_of_range));
  return sent > 0 ? delivered / sent : std::numeric_limits<double>::quiet_NaN();
}

double FinalMeanRadius(std::span<const PeerState> team, const Vec2& c) {
  double sum = 0;
  for (const PeerState& p : team) sum += (p.p_m - c).norm();
  return team.empty() ? 0.0 : sum / static_cast<double>(team.size());
}

void FillFormation(Result& r, const RunMetrics& m, std::span<const PeerState> team, const Vec2& c) {
  r.converged_since_s =
      m.converged_since_s() >= 0 ? m.converged_since_s() : std::numeric_limits<double>::quiet_NaN();
  r.predicted_radius_m = m.last_shape().predicted_radius_m;
  r.max_radius_error_m = m.last_shape().max_radius_error_m;
  r.max_gap_error_deg = m.last_shape().max_gap_error_rad * 180.0 / std::numbers::pi;
  r.min_pair_distance_m = m.min_pair_distance_m();
  r.min_obstacle_clearance_m = m.min_obstacle_clearance_m();
  r.final_mean_radius_m = FinalMeanRadius(team, c);
  r.active_robots = m.last_team_size();
}

Result RunOne(const Scenario& s) {
  Result r;
  r.alpha_m = s.navigation.formation.alpha_m;
  const auto t0 = std::chrono::steady_clock::now();
  const double dt = s.navigation.sample_time_s;
  RunMetrics metrics;
  if (s.kind == ScenarioKind::kNavigation) {
    // As formation_sim: samples 0..K, metrics about the first active
    // robot's centre copy.
    TeamState state = MakeTeamState(s);
    std::vector<TeamEvent> events;
    Vec2 c = Vec2::Zero(), c_before = Vec2::Zero();
    auto record = [&] {
      c_before = c;
      for (const TeamMember& m : state.members) {
        if (m.active) {
          c = m.centre.p_m;
          break;
        }
      }
      metrics.Add(s.navigation, static_cast<double>(state.step) * dt, state.exchange, c);
    };
    record();
    while (state.step < s.StepCount()) {
      StepTeam(s, state, events);
      record();
    }
    FillFormation(r, metrics, state.exchange, c);
    // As metrics.json: the centre's velocity over the last sample.
    const Vec2 c_v = state.step > 0 ? Vec2((c - c_before) / dt) : Vec2::Zero();
    r.end_state = EndStateName(ClassifyEndState(s.navigation.formation, s.navigation.agent.charge_C,
                                                state.exchange, c, c_v)
                                   .kind);
    r.delivered_fraction = DeliveredFraction(state.radio);
  } else {
    r.tracking = true;
    const OnboardModel onboard = s.Onboard();
    RobotTeamState state = MakeRobotTeamState(s);
    std::vector<TeamEvent> events;
    std::vector<MemberSample> samples;
    std::vector<PeerState> team;
    std::vector<Vec2> positions;
    std::vector<int> ids;
    for (const RobotSpec& rb : s.robots) ids.push_back(rb.id);
    TrackingMetrics tracking(ids);
    ContactMonitor contacts({s.FootprintRadius(), s.contacts.policy}, ids, s.navigation.obstacles,
                            dt);
    std::vector<int> present;
    std::vector<ContactEvent> contact_events;
    Vec2 c = Vec2::Zero();
    double sq[3] = {0, 0, 0};
    long long n = 0;
    while (state.step < s.StepCount()) {
      const long long step = state.step;
      StepRobotTeam(s, onboard, state, events, samples);
      team.clear();
      positions.clear();
      present.clear();
      for (const MemberSample& m : samples) {
        team.push_back(m.nav);
        positions.push_back(Vec2(m.pose.x_m, m.pose.y_m));
        present.push_back(m.robot_id);
        const TrackingOutput& o = m.out.tracking;
        sq[0] += o.rho_e_m * o.rho_e_m;
        sq[1] += o.phi_e_rad * o.phi_e_rad;
        sq[2] += o.theta_e_rad * o.theta_e_rad;
        r.max_rho_e_m = WorstOf(r.max_rho_e_m, std::abs(o.rho_e_m));
        ++n;
      }
      tracking.AddTeam(positions, s.navigation.obstacles);
      contact_events.clear();
      contacts.Add(step, present, positions, contact_events);
      if (!samples.empty()) c = samples.front().centre_m;
      metrics.Add(s.navigation, static_cast<double>(step) * dt, team, c);
    }
    FillFormation(r, metrics, team, c);
    if (n > 0) {
      r.rms_rho_e_m = std::sqrt(sq[0] / static_cast<double>(n));
      r.rms_phi_e_rad = std::sqrt(sq[1] / static_cast<double>(n));
      r.rms_theta_e_rad = std::sqrt(sq[2] / static_cast<double>(n));
    }
    r.min_robot_distance_m = tracking.min_robot_distance_m();
    r.min_robot_clearance_m = tracking.min_robot_clearance_m();
    r.contacts = contacts.contacts();
    r.time_in_contact_s = contacts.time_in_contact_s();
    r.min_separation_m = contacts.min_gap_m();
    r.min_body_clearance_m = contacts.min_obstacle_gap_m();
    r.delivered_fraction = DeliveredFraction(state.radio);
  }
  r.ok = true;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::string Csv(double x) {
  if (std::isnan(x)) return "";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}

/// A CSV field; the text is made printable first, so a field never holds a
/// line break (merge reads results.csv line by line).
std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (char ch : io::Printable(s)) out += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return out + "\"";
}

/// The metric columns of results.csv, in order (docs/benchmarks.md): a
/// --metric must be one of them.
const std::vector<std::string>& MetricNames() {
  static const std::vector<std::string> names = {"converged_since_s",
                                                 "active_robots",
                                                 "predicted_radius_m",
                                                 "final_mean_radius_m",
                                                 "radius_over_alpha",
                                                 "max_radius_error_m",
                                                 "relative_radius_error",
                                                 "max_gap_error_deg",
                                                 "min_inter_robot_distance_m",
                                                 "min_obstacle_clearance_m",
                                                 "rms_rho_e_m",
                                                 "rms_phi_e_rad",
                                                 "rms_theta_e_rad",
                                                 "max_rho_e_m",
                                                 "min_robot_distance_m",
                                                 "min_robot_clearance_m",
                                                 "contacts",
                                                 "time_in_contact_s",
                                                 "min_separation_m",
                                                 "min_body_clearance_m",
                                                 "end_state",
                                                 "delivered_fraction"};
  return names;
}

/// The metric fields of one valid run, in MetricNames order.
std::vector<std::string> MetricFields(const Result& x) {
  std::vector<std::string> f = {
      Csv(x.converged_since_s),
      std::to_string(x.active_robots),
      Csv(x.predicted_radius_m),
      Csv(x.final_mean_radius_m),
      Csv(x.final_mean_radius_m / x.alpha_m),
      Csv(x.max_radius_error_m),
      Csv(x.predicted_radius_m > 0 ? x.max_radius_error_m / x.predicted_radius_m : NAN),
      Csv(x.max_gap_error_deg),
      Csv(x.min_pair_distance_m),
      Csv(x.min_obstacle_clearance_m)};
  if (x.tracking) {
    for (const std::string& v :
         {Csv(x.rms_rho_e_m), Csv(x.rms_phi_e_rad), Csv(x.rms_theta_e_rad), Csv(x.max_rho_e_m),
          Csv(x.min_robot_distance_m), Csv(x.min_robot_clearance_m), std::to_string(x.contacts),
          Csv(x.time_in_contact_s), Csv(x.min_separation_m), Csv(x.min_body_clearance_m)}) {
      f.push_back(v);
    }
  } else {
    f.resize(f.size() + 10);
  }
  f.push_back(x.end_state);
  f.push_back(Csv(x.delivered_fraction));
  return f;
}

/// The columns (indices into MetricNames) of `chosen` (all when empty);
/// throws UsageError naming the valid ones for an unknown metric.
std::vector<size_t> MetricColumns(const std::vector<std::string>& chosen) {
  const std::vector<std::string>& names = MetricNames();
  std::vector<size_t> columns;
  if (chosen.empty()) {
    for (size_t i = 0; i < names.size(); ++i) columns.push_back(i);
    return columns;
  }
  for (const std::string& m : chosen) {
    const auto it = std::find(names.begin(), names.end(), m);
    if (it == names.end()) {
      std::string valid;
      for (const std::string& n : names) valid += (valid.empty() ? "" : ", ") + n;
      throw UsageError("--metric " + m + ": not a metric (one of " + valid + ")");
    }
    const size_t i = static_cast<size_t>(it - names.begin());
    if (std::find(columns.begin(), columns.end(), i) != columns.end())
      throw UsageError("--metric " + m + " is given twice");
    columns.push_back(i);
  }
  return columns;
}

/// A text field: as it is when that is plain printable text without quotes
/// (a value of a listed axis holds no comma), else quoted.
std::string Field(const std::string& s) {
  return s.find('"') == std::string::npos && io::Printable(s) == s ? s : Quote(s);
}

// ---------------------------------------------------------------------------
// Shards and sweep.json.
// ---------------------------------------------------------------------------

struct Shard {
  long k = 1, n = 1;  ///< the K-th (from 1) of N parts
  bool Has(size_t run) const { return static_cast<long>(run % static_cast<size_t>(n)) == k - 1; }
};

Shard ParseShard(const std::string& text) {
  const size_t slash = text.find('/');
  auto number = [&](const std::string& digits) {
    if (digits.empty() || digits.size() > 9 ||
        digits.find_first_not_of("0123456789") != std::string::npos)
      throw UsageError("--shard '" + text + "': expected K/N, e.g. 2/8 (K from 1 to N)");
    return std::stol(digits);
  };
  if (slash == std::string::npos) number("");
  Shard s{number(text.substr(0, slash)), number(text.substr(slash + 1))};
  if (s.n < 1) throw UsageError("--shard " + text + ": N must be at least 1");
  if (s.k < 1 || s.k > s.n)
    throw UsageError("--shard " + text + ": K must be in 1.." + std::to_string(s.n));
  return s;
}

/// FNV-1a (64 bit) of the scenario text: shards of a sweep must have read
/// the same file, wherever it was.
std::string Fnv1a(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

const char* kManifest = "sweep.json";

std::string ReadText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw UsageError(p.string() + ": cannot read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

using io::WriteFileAtomically;  // results.csv is never left truncated by an interrupted sweep

std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

void HeatMap(const fs::path& csv_path, const std::string& key_x, const std::string& key_y,
             const fs::path& out_dir, const std::vector<std::string>& metrics) {
  const fs::path script = fs::path(FORMATION_SOURCE_DIR) / "sweep" / "heatmap.py";
  std::string cmd = "/usr/bin/python3 '" + script.string() + "' '" + csv_path.string() + "' '" +
                    key_x + "' '" + key_y + "' '" + (out_dir / "heatmap.png").string() + "'";
  for (const std::string& m : metrics) cmd += " '" + m + "'";  // checked names: no quotes
  if (std::system(cmd.c_str()) != 0)
    std::cerr << "formation_sweep: warning: heat map failed (" << io::Printable(cmd) << ")\n";
}

/// `formation_sweep merge OUT DIR...`: the shards' rows, in run order, under
/// the common header; the heat map of a two-key grid.
int Merge(int argc, char** argv) {
  std::string out_dir;
  std::vector<std::string> dirs;
  bool no_plot = false;
  std::string shard_spec;
  CLI::App app{
      "formation_sweep merge: joins the outputs of formation_sweep --shard K/N (every K from 1\n"
      "to N, once) into OUT/results.csv and OUT/heatmap.png, the same as one unsharded run.\n\n"
      "  formation_sweep merge runs/sweep runs/sweep.shard1 runs/sweep.shard2 ...\n"};
  app.add_option("out", out_dir, "output directory of the merged sweep")->required();
  app.add_option("shards", dirs, "the shards' output directories")->required();
  app.add_flag("--no-plot", no_plot, "skip the heat map");
  bool force = false;
  app.add_flag("--force", force, "replace an existing OUT");
  if (const auto exit_code = formation::io::ParseCommandLine(app, argc - 1, argv + 1))
    return *exit_code;

  nlohmann::json sweep;  // the common part of the manifests
  std::string first_dir, header;
  long n = 0;
  std::map<long, std::string> shard_dir;
  std::map<size_t, std::string> rows;  // run -> line
  for (const std::string& dir : dirs) {
    const fs::path manifest_path = fs::path(dir) / kManifest;
    if (!fs::exists(manifest_path))
      throw UsageError(dir + ": not a formation_sweep output (no " + kManifest + ")");
    nlohmann::json m;
    try {
      m = nlohmann::json::parse(ReadText(manifest_path));
      (void)m.at("sweep").at("runs").get<size_t>();
      (void)m.at("shard").at(0).get<long>();
    } catch (const nlohmann::json::exception& e) {
      throw UsageError(manifest_path.string() + ": not a formation_sweep manifest (" + e.what() +
                       ")");
    }
    const long k = m["shard"][0].get<long>(), nk = m["shard"][1].get<long>();
    if (first_dir.empty()) {
      sweep = m["sweep"];
      first_dir = dir;
      n = nk;
    } else {
      if (m["sweep"] != sweep) {
        std::string what;
        for (const auto& [key, value] : sweep.items()) {
          if (!m["sweep"].contains(key) || m["sweep"][key] != value)
            what += (what.empty() ? "" : ", ") + key;
        }
        throw UsageError(dir + " is a shard of a different sweep than " + first_dir + " (" +
                         (what.empty() ? std::string("other keys") : what) + " differ)");
      }
      if (nk != n)
        throw UsageError(dir + " is shard " + std::to_string(k) + "/" + std::to_string(nk) + ", " +
                         first_dir + " one of " + std::to_string(n) + " shards");
    }
    if (k < 1 || k > nk) throw UsageError(manifest_path.string() + ": bad shard number");
    if (!shard_dir.emplace(k, dir).second)
      throw UsageError("shard " + std::to_string(k) + "/" + std::to_string(n) +
                       " given twice: " + shard_dir[k] + " and " + dir);

    // Its rows: exactly the runs of shard k, under the same header.
    const fs::path csv_path = fs::path(dir) / "results.csv";
    if (!fs::exists(csv_path)) throw UsageError(dir + ": no results.csv");
    const std::vector<std::string> lines = SplitLines(ReadText(csv_path));
    if (lines.empty()) throw UsageError(csv_path.string() + ": empty");
    if (header.empty()) header = lines[0];
    if (lines[0] != header)
      throw UsageError(csv_path.string() + ": header differs from " + first_dir + "'s");
    const size_t runs = sweep["runs"].get<size_t>();
    const Shard shard{k, n};
    size_t expected = 0;
    for (size_t r = 0; r < runs; ++r) expected += shard.Has(r) ? 1 : 0;
    for (size_t i = 1; i < lines.size(); ++i) {
      const std::string id = lines[i].substr(0, lines[i].find(','));
      size_t run = 0;
      if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos ||
          (run = std::stoul(id)) >= runs || !shard.Has(run) || rows.count(run)) {
        throw UsageError(csv_path.string() + ":" + std::to_string(i + 1) + ": run '" + id +
                         "' is not a run of shard " + std::to_string(k) + "/" + std::to_string(n) +
                         " (or repeated)");
      }
      rows[run] = lines[i];
    }
    if (lines.size() - 1 != expected)
      throw UsageError(csv_path.string() + ": " + std::to_string(lines.size() - 1) +
                       " rows, shard " + std::to_string(k) + "/" + std::to_string(n) + " has " +
                       std::to_string(expected) + " runs (an unfinished shard?)");
  }
  if (static_cast<long>(shard_dir.size()) != n) {
    std::string missing;
    for (long k = 1; k <= n; ++k) {
      if (!shard_dir.count(k)) missing += (missing.empty() ? "" : ", ") + std::to_string(k);
    }
    throw UsageError("missing shard(s) " + missing + " of " + std::to_string(n) + " (have " +
                     std::to_string(shard_dir.size()) + ")");
  }
  for (const auto& [k, dir] : shard_dir) {
    if (fs::exists(out_dir) && fs::equivalent(out_dir, dir))
      throw UsageError(out_dir + ": is shard " + std::to_string(k) + "'s directory");
  }
  io::PrepareOutputDirectory(out_dir, force);

  fs::create_directories(out_dir);
  std::string csv = header + "\n";
  for (const auto& [run, line] : rows) csv += line + "\n";
  const fs::path csv_path = fs::path(out_dir) / "results.csv";
  WriteFileAtomically(csv_path, csv);
  // The timings, in run order (wall time is not a result: it stays out of results.csv).
  std::map<size_t, std::string> timing;
  for (const auto& [k, dir] : shard_dir) {
    const fs::path t = fs::path(dir) / "timings.csv";
    if (!fs::exists(t)) continue;
    const std::vector<std::string> lines = SplitLines(ReadText(t));
    for (size_t i = 1; i < lines.size(); ++i) {
      const std::string id = lines[i].substr(0, lines[i].find(','));
      if (!id.empty() && id.find_first_not_of("0123456789") == std::string::npos)
        timing[std::stoul(id)] = lines[i];
    }
  }
  std::string timings = "run,wall_s\n";
  for (const auto& [run, line] : timing) timings += line + "\n";
  WriteFileAtomically(fs::path(out_dir) / "timings.csv", timings);
  nlohmann::json merged{{"sweep", sweep}, {"shard", {1, 1}}};
  WriteFileAtomically(fs::path(out_dir) / kManifest, merged.dump(2) + "\n");
  std::cout << "formation_sweep merge: " << n << " shards, " << rows.size() << " runs -> "
            << csv_path.string() << "\n";
  const auto& grid = sweep["grid"];
  if (grid.size() == 2 && sweep["random"].empty() && !no_plot) {
    auto key = [](const nlohmann::json& spec) {
      const std::string s = spec.get<std::string>();
      return s.substr(0, s.find('='));
    };
    std::vector<std::string> metrics;
    if (sweep.contains("metrics")) metrics = sweep["metrics"].get<std::vector<std::string>>();
    HeatMap(csv_path, key(grid[0]), key(grid[1]), out_dir, metrics);
  }
  return 0;
}

int Sweep(int argc, char** argv) {
  std::string scenario_path, out_dir;  // default: runs/<scenario file stem>.sweep
  std::vector<std::string> grid_specs, random_specs, set_specs, metric_names;
  bool force = false;
  int samples = 0, jobs = 0;
  unsigned long long seed = 1;
  bool no_plot = false;
  std::string shard_spec;
  CLI::App app{
      "formation_sweep: runs the simulator core over a grid or random samples of scenario\n"
      "parameters (any key, by its YAML path: numbers as ranges, any value as a list) on all\n"
      "cores; one CSV row per run.\n\n"
      "  formation_sweep scenarios/fig2_n4_alpha1.yaml \\\n"
      "      --grid formation.k_sk=0.1:50:2.5 --grid formation.k_r=1:500:25 --out runs/sweep\n"
      "  formation_sweep scenarios/integrated_alpha3_obstacle.yaml \\\n"
      "      --random tracking.k0=0.5:2 --random avoidance.k_p=1:6 --samples 40 --seed 3\n"
      "  formation_sweep scenarios/integrated_alpha3_obstacle_paper.yaml \\\n"
      "      --grid schedule.join=paper,continuous --grid tracking.k0=1:2:0.5 \\\n"
      "      --metric rms_rho_e_m --metric end_state --out runs/join\n\n"
      "Keys: formation.k_sk, formation.k_r, avoidance.k_p, tracking.k0,\n"
      "centre.law.force_N[0], robots[2].position_m[1], duration_s, ... (docs/scenarios.md).\n"
      "Every value is validated as in a scenario file. Writes DIR/results.csv (one row per\n"
      "run, the same bytes for the same command), DIR/timings.csv (wall time per run),\n"
      "DIR/sweep.json and, for two --grid keys, DIR/heatmap.png (/usr/bin/python3 with\n"
      "matplotlib). An existing DIR is refused (exit 2) unless --force.\n\n"
      "Sharded (e.g. a Slurm job array; README.md, \"Parameter sweeps\"):\n"
      "  formation_sweep SCENARIO ... --shard K/N --out DIR.K   (K = 1..N, any order, anywhere)\n"
      "  formation_sweep merge DIR DIR.1 ... DIR.N              (formation_sweep merge --help)\n\n"
      "Perturbation ensembles of a robot scenario (docs/ensembles.md):\n"
      "  formation_sweep ensemble SCENARIO --runs 200 --seed 1 (formation_sweep ensemble --help)"};
  app.add_option("scenario", scenario_path, "base scenario YAML file")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--grid", grid_specs,
                 "KEY=LO:HI:STEP: every value LO, LO+STEP, ... <= HI; or KEY=A,B,...: the\n"
                 "values listed (enum names, strings, numbers: schedule.join=paper,continuous)\n"
                 "(repeatable)");
  app.add_option("--random", random_specs,
                 "KEY=LO:HI: uniform random values (repeatable; needs --samples)");
  app.add_option("--samples", samples, "number of random samples")->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "seed of the random samples (default 1)");
  app.add_option(
      "--set", set_specs,
      "KEY=VALUE fixed for every run (repeatable), e.g. duration_s=5, schedule.join=paper");
  app.add_option("--metric", metric_names,
                 "a metric column of results.csv (repeatable): results.csv holds these (in this\n"
                 "order) and the heat map draws one panel each (default: every metric)");
  app.add_flag("--force", force, "replace an existing output directory");
  app.add_option("--jobs,-j", jobs, "parallel runs (default: all cores)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--out,-o", out_dir,
                 "output directory (default runs/<scenario file stem>.sweep, beside the run\n"
                 "formation_sim makes of it); an existing one is refused (exit 2)\n"
                 "unless --force");
  app.add_flag("--no-plot", no_plot, "skip the heat map");
  CLI::Option* shard_option =
      app.add_option("--shard", shard_spec,
                     "K/N: run only the K-th of N parts (runs r with r mod N = K-1); join the\n"
                     "parts with formation_sweep merge");
  if (const auto exit_code = formation::io::ParseCommandLine(app, argc, argv)) return *exit_code;

  try {
    if (grid_specs.empty() == random_specs.empty()) {
      throw UsageError(
          "give --grid KEY=LO:HI:STEP ... or --random KEY=LO:HI ... --samples N (not both)");
    }
    if (!random_specs.empty() && samples <= 0) throw UsageError("--random needs --samples N");
    if (!grid_specs.empty() && samples > 0)
      throw UsageError("--samples goes with --random, not --grid");
    std::vector<Axis> axes;
    for (const std::string& s : grid_specs) axes.push_back(ParseAxis(s, true));
    for (const std::string& s : random_specs) axes.push_back(ParseAxis(s, false));
    for (size_t i = 0; i < axes.size(); ++i) {
      for (size_t j = 0; j < i; ++j) {
        if (axes[i].key == axes[j].key) throw UsageError(axes[i].key + " is given twice");
      }
    }

    const Shard shard = shard_option->count() > 0 ? ParseShard(shard_spec) : Shard{};
    const std::vector<size_t> columns = MetricColumns(metric_names);
    if (out_dir.empty()) out_dir = io::DefaultRunDirectory(scenario_path).string() + ".sweep";
    io::PrepareOutputDirectory(out_dir, force);
    const std::string text = ReadText(scenario_path);
    YAML::Node base;
    // The base itself must be valid (and, like every YAML file read, free of
    // duplicate keys) before yaml-cpp loads it for editing; extends: is
    // resolved here, so every run reads the merged scenario.
    io::ParseScenario(text, scenario_path);
    try {
      base = YAML::Load(io::MergedScenarioText(scenario_path));
    } catch (const YAML::Exception& e) {
      throw io::ScenarioError(scenario_path + ": " + e.what());
    }
    for (const std::string& spec : set_specs) {
      const size_t eq = spec.find('=');
      if (eq == std::string::npos || eq == 0)
        throw UsageError("--set '" + spec + "': expected KEY=VALUE");
      const std::string value = spec.substr(eq + 1);
      if (IsNumber(value)) {
        SetNumber(base, spec.substr(0, eq), ParseDouble(value, spec.substr(0, eq)));
      } else {
        SetValue(base, spec.substr(0, eq), value, false);
      }
    }

    // The runs: a full grid, or `samples` random points.
    std::vector<std::vector<Cell>> points;
    if (!grid_specs.empty()) {
      size_t total = 1;
      for (const Axis& a : axes) total *= a.values.size();
      if (total > 1000000) throw UsageError("more than 1e6 runs in the grid");
      for (size_t r = 0; r < total; ++r) {
        std::vector<Cell> p(axes.size());
        size_t rest = r;
        for (size_t i = axes.size(); i-- > 0;) {
          p[i] = axes[i].values[rest % axes[i].values.size()];
          rest /= axes[i].values.size();
        }
        points.push_back(p);
      }
    } else {
      std::mt19937_64 rng(seed);
      for (int r = 0; r < samples; ++r) {
        std::vector<Cell> p;
        for (const Axis& a : axes) {
          const double x = std::uniform_real_distribution<double>(a.lo, a.hi)(rng);
          p.push_back({FormatNumber(x), Csv(x)});
        }
        points.push_back(p);
      }
    }

    // Every key must be a scenario key: check each with its first value, so
    // that a typo stops the sweep before it runs; every value of a listed
    // axis must be one the key takes (an enum's names).
    for (size_t i = 0; i < axes.size(); ++i) {
      std::vector<Cell> probes{points.front()[i]};
      if (!axes[i].numeric) probes = axes[i].values;
      for (const Cell& value : probes) {
        YAML::Node probe = YAML::Clone(base);
        SetValue(probe, axes[i].key, value.yaml, axes[i].numeric);
        try {
          io::ParseScenario(
              YAML::Dump(probe),
              "--" + std::string(grid_specs.empty() ? "random " : "grid ") + axes[i].key);
        } catch (const io::ScenarioError& e) {
          const std::string what = e.what();
          if (what.find("unknown key") != std::string::npos) {
            throw UsageError(axes[i].key + ": not a scenario key (" + what + ")");
          }
          std::istringstream lines(what);
          for (std::string line; std::getline(lines, line);) {
            if (line.find(" " + axes[i].key + ": expected") != std::string::npos) {
              throw UsageError(axes[i].key + "=" + value.yaml + ": not a value of " + axes[i].key +
                               " (" + line.substr(line.find(": expected") + 2) + ")");
            }
          }
          // Other errors are range errors of that value: reported per run.
        }
      }
    }

    // This shard's runs (all of them without --shard).
    std::vector<size_t> mine;
    for (size_t r = 0; r < points.size(); ++r) {
      if (shard.Has(r)) mine.push_back(r);
    }

    const unsigned n_jobs =
        jobs > 0 ? static_cast<unsigned>(jobs) : std::max(1u, std::thread::hardware_concurrency());
    std::vector<Result> results(points.size());
    std::atomic<size_t> next{0};
    // The team step's instruction set, chosen once here (same bits with any).
    const InstructionSet isa = BestInstructionSet();
    const auto t0 = std::chrono::steady_clock::now();
    auto worker = [&] {
      for (size_t i; (i = next.fetch_add(1)) < mine.size();) {
        const size_t r = mine[i];
        Result& out = results[r];
        try {
          YAML::Node doc = YAML::Clone(base);
          for (size_t i = 0; i < axes.size(); ++i)
            SetValue(doc, axes[i].key, points[r][i].yaml, axes[i].numeric);
          Scenario s = io::ParseScenario(YAML::Dump(doc), "run " + std::to_string(r));
          s.navigation.repulsion.instruction_set = isa;
          out = RunOne(s);
        } catch (const std::exception& e) {
          out.ok = false;
          out.error = e.what();
        }
      }
    };
    std::vector<std::thread> pool;
    const size_t threads = std::max<size_t>(1, std::min<size_t>(n_jobs, mine.size()));
    for (size_t j = 0; j < threads; ++j) pool.emplace_back(worker);
    for (std::thread& t : pool) t.join();
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    fs::create_directories(out_dir);
    const fs::path csv_path = fs::path(out_dir) / "results.csv";
    std::ostringstream csv, timings;
    timings << "run,wall_s\n";
    csv << "run";
    for (const Axis& a : axes) csv << "," << a.key;
    csv << ",status";
    for (const size_t c : columns) csv << "," << MetricNames()[c];
    csv << ",error\n";
    size_t failed = 0;
    for (const size_t r : mine) {
      const Result& x = results[r];
      csv << r;
      for (size_t i = 0; i < axes.size(); ++i)
        csv << "," << (axes[i].numeric ? points[r][i].csv : Field(points[r][i].csv));
      if (!x.ok) {
        ++failed;
        csv << ",invalid" << std::string(columns.size(), ',') << "," << Quote(x.error) << "\n";
        continue;
      }
      timings << r << "," << Csv(x.wall_s) << "\n";
      const bool finite =
          std::isfinite(x.max_radius_error_m) && std::isfinite(x.final_mean_radius_m);
      csv << "," << (finite ? "ok" : "diverged");
      const std::vector<std::string> fields = MetricFields(x);
      for (const size_t c : columns) csv << "," << fields[c];
      csv << ",\n";
    }
    WriteFileAtomically(csv_path, csv.str());
    WriteFileAtomically(fs::path(out_dir) / "timings.csv", timings.str());
    // What merge needs to recognise the shards of one sweep.
    nlohmann::json manifest{{"sweep",
                             {{"scenario_fnv1a", Fnv1a(text)},
                              {"grid", grid_specs},
                              {"random", random_specs},
                              {"samples", samples},
                              {"seed", random_specs.empty() ? 0ull : seed},
                              {"set", set_specs},
                              {"metrics", metric_names},
                              {"runs", points.size()}}},
                            {"shard", {shard.k, shard.n}}};
    WriteFileAtomically(fs::path(out_dir) / kManifest, manifest.dump(2) + "\n");
    std::cout << "formation_sweep: "
              << (shard.n > 1 ? "shard " + std::to_string(shard.k) + "/" + std::to_string(shard.n) +
                                    ": " + std::to_string(mine.size()) + " of "
                              : std::string())
              << points.size() << " runs (" << failed << " invalid) in " << wall << " s on "
              << threads << " threads -> " << csv_path.string() << "\n";
    for (const size_t r : mine) {
      if (failed > 0 && !results[r].ok) {
        std::cerr << "formation_sweep: run " << r << ": " << io::Printable(results[r].error)
                  << "\n";
        break;  // one example; every message is in the CSV
      }
    }

    // A shard's heat map would show a part of the grid: merge draws it.
    if (grid_specs.size() == 2 && !no_plot && shard.n == 1)
      HeatMap(csv_path, axes[0].key, axes[1].key, out_dir, metric_names);
    return 0;
  } catch (const UsageError& e) {
    std::cerr << "formation_sweep: " << io::Printable(e.what()) << "\n";
    return 2;
  } catch (const io::ScenarioError& e) {
    std::cerr << "formation_sweep: " << e.what() << "\n";
    return 2;
  } catch (const io::OutputExists& e) {
    std::cerr << "formation_sweep: " << io::Printable(e.what()) << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "formation_sweep: " << io::Printable(e.what()) << "\n";
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  // Perturbation ensembles of a robot scenario (ensemble.cpp).
  if (argc >= 2 && std::string(argv[1]) == "ensemble")
    return formation::sweep::EnsembleMain(argc - 1, argv + 1);
  if (argc >= 2 && std::string(argv[1]) == "merge") {
    try {
      return Merge(argc, argv);
    } catch (const UsageError& e) {
      std::cerr << "formation_sweep merge: " << io::Printable(e.what()) << "\n";
      return 2;
    } catch (const io::OutputExists& e) {
      std::cerr << "formation_sweep merge: " << io::Printable(e.what()) << "\n";
      return 2;
    } catch (const std::exception& e) {
      std::cerr << "formation_sweep merge: " << io::Printable(e.what()) << "\n";
      return 1;
    }
  }
  return Sweep(argc, argv);
}
