// formation_sweep ensemble: runs one robot scenario (integrated or tracking)
// under seeded random perturbations and writes one CSV row per run with the
// claims' measures (docs/paper_vs_repaired.md, "Claims over ensembles").
//
// Each run's perturbation is drawn from its own random stream, a hash of
// (seed, run, family), so a run is the same whatever --runs, --jobs or the
// other families are; the perturbed scenario goes through io::ParseScenario
// like a file, and `--emit-scenario RUN FILE` writes it out so that
// formation_sim reproduces the run with every output file.
#include "ensemble.hpp"

#include <yaml-cpp/yaml.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "formation/contacts.hpp"
#include "formation/metrics.hpp"
#include "formation/onboard.hpp"
#include "formation/robot_dynamics.hpp"
#include "formation/team.hpp"
#include "formation_io/command_line.hpp"
#include "formation_io/printable.hpp"
#include "formation_io/scenario_file.hpp"

namespace formation::sweep {
namespace {

namespace fs = std::filesystem;

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// ---------------------------------------------------------------------------
// The perturbation families and their declared ranges.
// ---------------------------------------------------------------------------

/// The ranges every run's perturbation is drawn from (uniformly).
struct EnsembleRanges {
  double start_jitter_m = 0.5;    ///< each start moved by a vector in a disc of this radius [m]
  double start_gap_m = 0.2;       ///< starts redrawn until every body gap is at least this [m]
  double obstacle_shift_m = 2.0;  ///< each obstacle centre moved within a disc of this radius [m]
  int min_robots = 3;             ///< team size from min_robots ...
  int max_robots = 6;             ///< ... to max_robots (extra robots near the base starts)
  double added_robot_margin_m = 1.5;  ///< extra robots: base starts' bounding box grown by this [m]
  double governor_lo = 0.5;           ///< governor torque fraction from ... [1]
  double governor_hi = 1.0;           ///< ... to [1]
  /// constant wheel disturbance up to this fraction of the actuator's torque
  /// limit per wheel, either sign (limit-free robots: of 1 N m) [1]
  double disturbance_fraction = 0.05;
  double mismatch = 0.2;  ///< plant mass and inertia = model's x (1 +- this), independently [1]
};

enum Family : int {
  kJitter = 0,
  kObstacle,
  kTeam,
  kGovernor,
  kDisturbance,
  kMismatch,
  kFamilyCount
};
const char* const kFamilyNames[kFamilyCount] = {"jitter",   "obstacle",    "team",
                                                "governor", "disturbance", "mismatch"};

/// A counter-based stream: SplitMix64 over (seed, run, family).
class Stream {
 public:
  Stream(std::uint64_t seed, std::uint64_t run, int family)
      : state_(Mix(Mix(seed) ^ Mix(run + 0x632be59bd9b4e019ull) ^
                   Mix(static_cast<std::uint64_t>(family) + 0x9e3779b97f4a7c15ull))) {}
  /// Uniform in [0, 1) with 53 bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// A point uniform in the disc of radius r.
  Vec2 Disc(double r) {
    const double rho = r * std::sqrt(Uniform());
    const double phi = 2.0 * std::numbers::pi * Uniform();
    return {rho * std::cos(phi), rho * std::sin(phi)};
  }

 private:
  static std::uint64_t Mix(std::uint64_t z) {
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  std::uint64_t Next() { return Mix(state_++); }
  std::uint64_t state_;
};

/// What one run drew (NaN: the family is off for this run).
struct Perturbation {
  int robots = 0;                   ///< team size
  double max_start_offset_m = NAN;  ///< largest start offset of a base robot [m]
  int start_draws = 0;              ///< draws until the starts' bodies kept start_gap_m
  Vec2 obstacle_shift_m{NAN, NAN};  ///< shift of every obstacle [m]
  double governor_fraction = NAN;
  Vec2 disturbance_Nm{NAN, NAN};  ///< (left, right) constant torque [N m]
  double plant_mass_factor = NAN;
  double plant_inertia_factor = NAN;
};

std::string Number(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

YAML::Node Pair(double a, double b) {
  YAML::Node n(YAML::NodeType::Sequence);
  n.push_back(Number(a));
  n.push_back(Number(b));
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

/// The base of every run: the scenario's YAML (with --preset applied) and
/// what the draws need from it.
struct Base {
  YAML::Node doc;
  Scenario scenario;
  std::vector<Vec2> starts;
  bool families[kFamilyCount] = {};
};

double TorqueScale(const RobotParams& r) {
  return r.actuator.kind == ActuatorKind::kUnlimited ? 1.0 : r.actuator.max_torque_Nm;
}

/// Run `run`'s scenario YAML and what was drawn.
std::pair<YAML::Node, Perturbation> Perturb(const Base& base, const EnsembleRanges& R,
                                            std::uint64_t seed, std::uint64_t run) {
  YAML::Node doc = YAML::Clone(base.doc);
  Perturbation p;
  const Scenario& s = base.scenario;
  const double footprint = s.FootprintRadius();

  // Team size and starts: the base robots (first ones kept when smaller),
  // extra robots drawn in the grown bounding box of the base starts.
  int n = static_cast<int>(base.starts.size());
  if (base.families[kTeam]) {
    Stream t(seed, run, kTeam);
    n = R.min_robots + std::min(R.max_robots - R.min_robots,
                                static_cast<int>(t.Uniform() * (R.max_robots - R.min_robots + 1)));
  }
  p.robots = n;
  Vec2 lo = base.starts.front(), hi = base.starts.front();
  for (const Vec2& q : base.starts) {
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  lo.array() -= R.added_robot_margin_m;
  hi.array() += R.added_robot_margin_m;
  Stream js(seed, run, kJitter), ts(seed, run, kTeam + 100);
  std::vector<Vec2> starts;
  const int base_n = static_cast<int>(base.starts.size());
  for (int draw = 1;; ++draw) {
    if (draw > 1000) throw UsageError("no start set with body gaps >= start_gap_m in 1000 draws");
    starts.clear();
    p.max_start_offset_m = base.families[kJitter] ? 0.0 : NAN;
    for (int k = 0; k < n; ++k) {
      Vec2 q;
      if (k < base_n) {
        q = base.starts[static_cast<size_t>(k)];
        if (base.families[kJitter]) {
          const Vec2 d = js.Disc(R.start_jitter_m);
          q += d;
          p.max_start_offset_m = std::max(p.max_start_offset_m, d.norm());
        }
      } else {
        q = Vec2(ts.Uniform(lo.x(), hi.x()), ts.Uniform(lo.y(), hi.y()));
      }
      starts.push_back(q);
    }
    bool clear = true;
    for (int i = 0; i < n && clear; ++i) {
      for (int j = i + 1; j < n && clear; ++j) {
        clear = (starts[i] - starts[j]).norm() - 2.0 * footprint >= R.start_gap_m;
      }
    }
    if (clear) {
      p.start_draws = draw;
      break;
    }
  }
  YAML::Node robots(YAML::NodeType::Sequence);
  int next_id = 0;
  for (const RobotSpec& r : s.robots) next_id = std::max(next_id, r.id + 1);
  for (int k = 0; k < n; ++k) {
    YAML::Node r = k < base_n ? YAML::Clone(doc["robots"][static_cast<size_t>(k)])
                              : YAML::Node(YAML::NodeType::Map);
    if (k >= base_n) {
      r["id"] = next_id++;
      r["heading_rad"] = 0.0;
    }
    r["position_m"] = Pair(starts[static_cast<size_t>(k)].x(), starts[static_cast<size_t>(k)].y());
    robots.push_back(r);
  }
  doc["robots"] = robots;

  if (base.families[kObstacle]) {
    Stream o(seed, run, kObstacle);
    p.obstacle_shift_m = o.Disc(R.obstacle_shift_m);
    for (size_t i = 0; i < s.navigation.obstacles.size(); ++i) {
      const Vec2 c = s.navigation.obstacles[i].centre_m + p.obstacle_shift_m;
      doc["obstacles"][i]["centre_m"] = Pair(c.x(), c.y());
    }
  }
  if (base.families[kGovernor]) {
    Stream g(seed, run, kGovernor);
    p.governor_fraction = g.Uniform(R.governor_lo, R.governor_hi);
    doc["schedule"]["governor_torque_fraction"] = Number(p.governor_fraction);
  }
  if (base.families[kDisturbance]) {
    Stream d(seed, run, kDisturbance);
    const double a = R.disturbance_fraction * TorqueScale(s.robot);
    p.disturbance_Nm = Vec2(d.Uniform(-a, a), d.Uniform(-a, a));
    YAML::Node dist(YAML::NodeType::Map);
    dist["kind"] = "constant";
    dist["amplitude_Nm"] = Pair(p.disturbance_Nm.x(), p.disturbance_Nm.y());
    doc["disturbance"] = dist;
  }
  if (base.families[kMismatch]) {
    Stream m(seed, run, kMismatch);
    p.plant_mass_factor = m.Uniform(1.0 - R.mismatch, 1.0 + R.mismatch);
    p.plant_inertia_factor = m.Uniform(1.0 - R.mismatch, 1.0 + R.mismatch);
    doc["robot"]["plant"]["mass_kg"] = Number(s.robot.mass_kg * p.plant_mass_factor);
    doc["robot"]["plant"]["inertia_kgm2"] = Number(s.robot.inertia_kgm2 * p.plant_inertia_factor);
  }
  return {doc, p};
}

// ---------------------------------------------------------------------------
// One run and its measures.
// ---------------------------------------------------------------------------

struct Measures {
  std::string status = "ok";  ///< ok, diverged (non-finite state), invalid (scenario error)
  std::string error;
  double end_time_s = 0;
  int contacts = 0;
  double time_in_contact_s = 0, min_separation_m = 0, min_body_clearance_m = 0;
  double min_robot_clearance_m = 0;    ///< of the robots' centres (< 0: entered an obstacle)
  double actuator_limit_fraction = 0;  ///< max over wheels of time at the torque limit / run
  double governor_bound_fraction = 0;  ///< max over robots of time the governor is at its bound
  int max_mode_switches = 0;
  long long switch_bound = -1;    ///< floor(run / dwell) + 1 with a dwell, else -1
  double reverse_fraction = 0;    ///< max over robots of time in the reverse mode / run
  double torque_tv_Nm = 0;        ///< max over robots of sum_k |tau_k - tau_k-1| over both wheels
  double final_radius_error = 0;  ///< robots' final max radius error about their centroid / r*
  double final_gap_error_deg = 0;
  std::string end_state;
  int straggler = -1;
};

bool Finite(const RobotState& r) {
  constexpr double kBound = 1e9;  // as formation_sim: beyond it a run has diverged
  for (double x : {r.x_m, r.y_m, r.theta_rad, r.v_mps, r.omega_radps}) {
    if (!std::isfinite(x) || std::abs(x) > kBound) return false;
  }
  return true;
}

/// Whether the governor's wheel torque, recovered from the reference it
/// produced (UnicycleReference of its state and accelerations), lies at the
/// bound of its scaled actuator.
bool GovernorAtBound(const RobotParams& governor, const Reference& ref) {
  if (ref.stationary || governor.actuator.kind == ActuatorKind::kUnlimited) return false;
  const double c = std::cos(ref.theta_rad), s = std::sin(ref.theta_rad);
  const double v = ref.xd_mps * c + ref.yd_mps * s;
  const double v_dot = ref.xdd_mps2 * c + ref.ydd_mps2 * s;
  const WheelTorques tau =
      TorquesForAccelerations(governor, Eigen::Vector2d(v_dot, ref.thetadd_radps2));
  const Eigen::Vector2d w = WheelSpeeds(governor, v, ref.thetad_radps);
  const double t[2] = {tau.left_Nm, tau.right_Nm};
  for (int k = 0; k < 2; ++k) {
    const TorqueBounds b = WheelTorqueBounds(governor.actuator, w[k]);
    const double tol = 1e-6 * std::max(1.0, governor.actuator.max_torque_Nm);
    if (t[k] >= b.hi_Nm - tol || t[k] <= b.lo_Nm + tol) return true;
  }
  return false;
}

Measures RunOne(const Scenario& s) {
  Measures m;
  const double dt = s.navigation.sample_time_s;
  const OnboardModel onboard = s.Onboard();
  RobotTeamState state = MakeRobotTeamState(s);
  std::vector<TeamEvent> events;
  std::vector<MemberSample> samples;
  std::vector<Vec2> positions;
  std::vector<int> ids, present;
  for (const RobotSpec& rb : s.robots) ids.push_back(rb.id);
  const size_t n = ids.size();
  auto index_of = [&](int id) {
    return static_cast<size_t>(std::find(ids.begin(), ids.end(), id) - ids.begin());
  };
  TrackingMetrics tracking(ids);
  ContactMonitor contacts({s.FootprintRadius(), s.contacts.policy}, ids, s.navigation.obstacles,
                          dt);
  std::vector<ContactEvent> contact_events;
  const double governor_fraction = s.schedule.governor_torque_fraction;
  const RobotParams governor = GovernorRobot(s.robot, governor_fraction);
  std::vector<double> reverse_s(n, 0.0), governor_s(n, 0.0), tv(n, 0.0);
  std::vector<WheelTorques> last_tau(n);
  std::vector<bool> has_tau(n, false);
  std::vector<RobotState> last_pose(n);
  bool diverged = false;
  while (state.step < s.StepCount()) {
    const long long step = state.step;
    StepRobotTeam(s, onboard, state, events, samples);
    positions.clear();
    present.clear();
    for (const MemberSample& ms : samples) {
      const size_t i = index_of(ms.robot_id);
      if (!Finite(ms.pose)) diverged = true;
      positions.push_back(Vec2(ms.pose.x_m, ms.pose.y_m));
      present.push_back(ms.robot_id);
      last_pose[i] = ms.pose;
      const TrackingOutput& o = ms.out.tracking;
      tracking.Add(ms.robot_id, ms.pose, ms.out.reference, o, s.Plant(), dt, false);
      if (o.mode == TrackingMode::kReverse) reverse_s[i] += dt;
      if (governor_fraction > 0.0 && GovernorAtBound(governor, ms.out.reference))
        governor_s[i] += dt;
      if (has_tau[i]) {
        tv[i] += std::abs(o.torques.left_Nm - last_tau[i].left_Nm) +
                 std::abs(o.torques.right_Nm - last_tau[i].right_Nm);
      }
      last_tau[i] = o.torques;
      has_tau[i] = true;
    }
    if (diverged) {
      m.end_time_s = static_cast<double>(step) * dt;
      break;
    }
    tracking.AddTeam(positions, s.navigation.obstacles);
    contact_events.clear();
    contacts.Add(step, present, positions, contact_events);
    m.end_time_s = static_cast<double>(step + 1) * dt;
  }
  const double run_s = std::max(m.end_time_s, dt);
  m.contacts = contacts.contacts();
  m.time_in_contact_s = contacts.time_in_contact_s();
  m.min_separation_m = contacts.min_gap_m();
  m.min_body_clearance_m = contacts.min_obstacle_gap_m();
  m.min_robot_clearance_m = tracking.min_robot_clearance_m();
  for (size_t i = 0; i < n; ++i) {
    const RobotTrackingStats& r = tracking.robots()[i];
    m.actuator_limit_fraction =
        std::max({m.actuator_limit_fraction, r.torque_saturated_s[0] / run_s,
                  r.torque_saturated_s[1] / run_s});
    m.max_mode_switches = std::max(m.max_mode_switches, r.mode_switches);
    m.reverse_fraction = std::max(m.reverse_fraction, reverse_s[i] / run_s);
    m.governor_bound_fraction = std::max(m.governor_bound_fraction, governor_s[i] / run_s);
    m.torque_tv_Nm = std::max(m.torque_tv_Nm, tv[i]);
  }
  if (s.tracking.mode_dwell_samples > 0) {
    m.switch_bound = static_cast<long long>(state.step) / s.tracking.mode_dwell_samples + 1;
  }
  if (diverged) {
    m.status = "diverged";
    m.final_radius_error = std::numeric_limits<double>::infinity();
    m.final_gap_error_deg = std::numeric_limits<double>::infinity();
    m.end_state = EndStateName(EndStateKind::kNotConverged);
    return m;
  }
  // The robots' final formation about their centroid (as metrics.json's
  // robot_formation) and its end state, velocities from the poses.
  std::vector<PeerState> robots;
  Vec2 centroid = Vec2::Zero(), centroid_v = Vec2::Zero();
  for (size_t i = 0; i < n; ++i) {
    const RobotState& q = last_pose[i];
    const Vec2 v = q.v_mps * Vec2(std::cos(q.theta_rad), std::sin(q.theta_rad));
    robots.push_back({ids[i], Vec2(q.x_m, q.y_m), v});
    centroid += robots.back().p_m;
    centroid_v += v;
  }
  centroid /= static_cast<double>(n);
  centroid_v /= static_cast<double>(n);
  std::vector<double> scratch;
  const FormationShape shape =
      MeasureShape(s.navigation.formation, s.navigation.agent.charge_C, robots, centroid, scratch);
  m.final_radius_error = shape.max_radius_error_m / shape.predicted_radius_m;
  m.final_gap_error_deg = shape.max_gap_error_rad * 180.0 / std::numbers::pi;
  const EndState end = ClassifyTeamEndState(s.navigation.formation, s.navigation.agent.charge_C,
                                            s.navigation.obstacles, robots, centroid, centroid_v);
  m.end_state = EndStateName(end.kind);
  if (!end.straggler_robots.empty()) m.straggler = end.straggler_robots.front();
  return m;
}

std::string Csv(double x) {
  if (std::isnan(x)) return "";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}

std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (char ch : io::Printable(s)) out += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return out + "\"";
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UsageError(path + ": cannot read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteText(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".partial";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) throw std::runtime_error(tmp.string() + ": cannot write");
  }
  fs::rename(tmp, path);
}

nlohmann::json RangesJson(const EnsembleRanges& R) {
  return {{"start_jitter_m", R.start_jitter_m},
          {"start_gap_m", R.start_gap_m},
          {"obstacle_shift_m", R.obstacle_shift_m},
          {"robots", {R.min_robots, R.max_robots}},
          {"added_robot_margin_m", R.added_robot_margin_m},
          {"governor_fraction", {R.governor_lo, R.governor_hi}},
          {"disturbance_fraction", R.disturbance_fraction},
          {"mismatch", R.mismatch}};
}

}  // namespace

int EnsembleMain(int argc, char** argv) {
  std::string scenario_path, out_dir = "ensemble_out", families_spec, preset, emit_file;
  int runs = 200, jobs = 0;
  long long emit_run = -1;
  unsigned long long seed = 1;
  CLI::App app{
      "formation_sweep ensemble: runs a robot scenario (integrated or tracking) under seeded\n"
      "random perturbations and writes DIR/runs.csv (one row per run: what was drawn and the\n"
      "measures of docs/paper_vs_repaired.md, the same bytes for the same command whatever\n"
      "--jobs), DIR/ensemble.json (scenario hash, seed, families, declared ranges).\n\n"
      "  formation_sweep ensemble scenarios/integrated_alpha3_obstacle.yaml --runs 200 --seed 1\n"
      "  formation_sweep ensemble SCENARIO --seed 1 --emit-scenario 17 run17.yaml\n"
      "      (run 17's perturbed scenario; formation_sim run17.yaml reproduces it)\n\n"
      "Families (each run draws every family named in --families from its own stream):\n"
      "  jitter: every start moved within 0.5 m (starts redrawn until bodies are 0.2 m apart)\n"
      "  obstacle: every obstacle moved within 2 m\n"
      "  team: 3 to 6 robots (the first base robots; extra ones near the base starts)\n"
      "  governor: schedule.governor_torque_fraction in [0.5, 1] (only if the scenario has one)\n"
      "  disturbance: constant wheel torques up to 5 % of the torque limit (1 N m unlimited)\n"
      "  mismatch: robot.plant mass and inertia = the model's x [0.8, 1.2], independently"};
  app.add_option("scenario", scenario_path, "base scenario YAML file (integrated or tracking)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--runs,-n", runs, "number of runs (default 200)")->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "seed of the draws (default 1)");
  app.add_option("--families", families_spec,
                 "comma-separated subset of jitter,obstacle,team,governor,disturbance,mismatch "
                 "(default: all; none: every run is the base scenario)");
  app.add_option("--preset", preset, "robot.preset for every run (e.g. pioneer3dx)");
  app.add_option("--jobs,-j", jobs, "parallel runs (default: all cores)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--out,-o", out_dir, "output directory (default ensemble_out)");
  app.add_option("--emit-scenario", emit_file,
                 "with --run: write that run's perturbed scenario to this file and exit");
  app.add_option("--run", emit_run, "the run of --emit-scenario")->check(CLI::NonNegativeNumber);
  if (const auto exit_code = io::ParseCommandLine(app, argc, argv)) return *exit_code;

  try {
    if (emit_file.empty() != (emit_run < 0))
      throw UsageError("--emit-scenario FILE and --run RUN go together");
    const EnsembleRanges ranges;
    Base base;
    std::vector<std::string> families;
    if (families_spec.empty()) {
      for (const char* name : kFamilyNames) families.push_back(name);
    } else {
      std::stringstream in(families_spec);
      for (std::string f; std::getline(in, f, ',');) {
        if (f != "none") families.push_back(f);  // none: every run is the base scenario
      }
    }
    for (const std::string& f : families) {
      const auto it = std::find_if(std::begin(kFamilyNames), std::end(kFamilyNames),
                                   [&](const char* name) { return f == name; });
      if (it == std::end(kFamilyNames))
        throw UsageError("--families: unknown family '" + f +
                         "' (expected jitter, obstacle, team, governor, disturbance, mismatch)");
      base.families[it - std::begin(kFamilyNames)] = true;
    }
    const std::string text = ReadText(scenario_path);
    io::ParseScenario(text, scenario_path);  // the base must be valid as it stands
    try {
      base.doc = YAML::Load(text);
    } catch (const YAML::Exception& e) {
      throw io::ScenarioError(scenario_path + ": " + e.what());
    }
    if (!preset.empty()) base.doc["robot"]["preset"] = preset;
    base.scenario = io::ParseScenario(YAML::Dump(base.doc), scenario_path + " (--preset)");
    const Scenario& s = base.scenario;
    if (s.kind == ScenarioKind::kNavigation)
      throw UsageError(scenario_path + ": a navigation scenario (the ensemble needs robots)");
    if (s.robots.empty()) throw UsageError(scenario_path + ": no robots");
    for (const RobotSpec& r : s.robots) base.starts.push_back(r.position_m);
    std::vector<std::string> skipped;
    if (base.families[kGovernor] && !(s.schedule.governor_torque_fraction > 0.0)) {
      base.families[kGovernor] = false;  // no governed reference to vary
      skipped.push_back("governor");
    }
    if (base.families[kObstacle] && s.navigation.obstacles.empty()) {
      base.families[kObstacle] = false;
      skipped.push_back("obstacle");
    }

    if (!emit_file.empty()) {
      const auto [doc, p] = Perturb(base, ranges, seed, static_cast<std::uint64_t>(emit_run));
      YAML::Node out = YAML::Clone(doc);
      out["name"] =
          s.name + "_ensemble_seed" + std::to_string(seed) + "_run" + std::to_string(emit_run);
      io::ParseScenario(YAML::Dump(out), emit_file);
      std::ofstream f(emit_file, std::ios::binary | std::ios::trunc);
      f << "# formation_sweep ensemble " << fs::path(scenario_path).filename().string()
        << (preset.empty() ? "" : " --preset " + preset)
        << (families_spec.empty() ? "" : " --families " + families_spec) << " --seed " << seed
        << " --run " << emit_run << "\n"
        << YAML::Dump(out) << "\n";
      if (!f) throw std::runtime_error(emit_file + ": cannot write");
      return 0;
    }

    std::vector<Perturbation> drawn(static_cast<size_t>(runs));
    std::vector<Measures> results(static_cast<size_t>(runs));
    std::atomic<size_t> next{0};
    const InstructionSet isa = BestInstructionSet();
    auto worker = [&] {
      for (size_t r; (r = next.fetch_add(1)) < results.size();) {
        try {
          auto [doc, p] = Perturb(base, ranges, seed, r);
          drawn[r] = p;
          Scenario run = io::ParseScenario(YAML::Dump(doc), "run " + std::to_string(r));
          run.navigation.repulsion.instruction_set = isa;
          results[r] = RunOne(run);
        } catch (const std::exception& e) {
          results[r].status = "invalid";
          results[r].error = e.what();
        }
      }
    };
    const unsigned n_jobs =
        jobs > 0 ? static_cast<unsigned>(jobs) : std::max(1u, std::thread::hardware_concurrency());
    std::vector<std::thread> pool;
    for (unsigned j = 0; j < std::min<unsigned>(n_jobs, static_cast<unsigned>(runs)); ++j)
      pool.emplace_back(worker);
    for (std::thread& t : pool) t.join();

    fs::create_directories(out_dir);
    std::ostringstream csv;
    csv << "run,robots,max_start_offset_m,start_draws,obstacle_dx_m,obstacle_dy_m,"
           "governor_fraction,disturbance_left_Nm,disturbance_right_Nm,plant_mass_factor,"
           "plant_inertia_factor,status,end_time_s,contacts,time_in_contact_s,min_separation_m,"
           "min_body_clearance_m,min_robot_clearance_m,actuator_limit_fraction,"
           "governor_bound_fraction,max_mode_switches,switch_bound,reverse_fraction,torque_tv_Nm,"
           "final_radius_error,final_gap_error_deg,end_state,straggler,error\n";
    size_t invalid = 0;
    for (size_t r = 0; r < results.size(); ++r) {
      const Perturbation& p = drawn[r];
      const Measures& m = results[r];
      csv << r << "," << p.robots << "," << Csv(p.max_start_offset_m) << "," << p.start_draws << ","
          << Csv(p.obstacle_shift_m.x()) << "," << Csv(p.obstacle_shift_m.y()) << ","
          << Csv(p.governor_fraction) << "," << Csv(p.disturbance_Nm.x()) << ","
          << Csv(p.disturbance_Nm.y()) << "," << Csv(p.plant_mass_factor) << ","
          << Csv(p.plant_inertia_factor) << "," << m.status;
      if (m.status == "invalid") {
        ++invalid;
        csv << std::string(16, ',') << "," << Quote(m.error) << "\n";
        continue;
      }
      csv << "," << Csv(m.end_time_s) << "," << m.contacts << "," << Csv(m.time_in_contact_s) << ","
          << Csv(m.min_separation_m) << "," << Csv(m.min_body_clearance_m) << ","
          << Csv(m.min_robot_clearance_m) << "," << Csv(m.actuator_limit_fraction) << ","
          << Csv(m.governor_bound_fraction) << "," << m.max_mode_switches << ","
          << (m.switch_bound >= 0 ? std::to_string(m.switch_bound) : std::string()) << ","
          << Csv(m.reverse_fraction) << "," << Csv(m.torque_tv_Nm) << ","
          << Csv(m.final_radius_error) << "," << Csv(m.final_gap_error_deg) << "," << m.end_state
          << "," << (m.straggler >= 0 ? std::to_string(m.straggler) : std::string()) << ",\n";
    }
    WriteText(fs::path(out_dir) / "runs.csv", csv.str());
    std::vector<std::string> active;
    for (int f = 0; f < kFamilyCount; ++f) {
      if (base.families[f]) active.push_back(kFamilyNames[f]);
    }
    char hash[20];
    std::uint64_t h = 14695981039346656037ull;
    for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
    std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(h));
    const nlohmann::json manifest{
        {"scenario", scenario_path},
        {"scenario_fnv1a", hash},
        {"preset", preset},
        {"seed", seed},
        {"runs", runs},
        {"families", active},
        {"families_not_applicable", skipped},
        {"ranges", RangesJson(ranges)},
        {"footprint_radius_m", s.FootprintRadius()},
        {"model_mass_kg", s.robot.mass_kg},
        {"model_inertia_kgm2", s.robot.inertia_kgm2},
        {"torque_scale_Nm", TorqueScale(s.robot)},
        {"duration_s", s.duration_s},
        {"mode_dwell_s", s.tracking.mode_dwell_samples * s.navigation.sample_time_s}};
    WriteText(fs::path(out_dir) / "ensemble.json", manifest.dump(2) + "\n");
    std::cout << "formation_sweep ensemble: " << runs << " runs (" << invalid << " invalid) -> "
              << (fs::path(out_dir) / "runs.csv").string() << "\n";
    if (invalid > 0) {
      for (const Measures& m : results) {
        if (m.status == "invalid") {
          std::cerr << "formation_sweep ensemble: " << io::Printable(m.error) << "\n";
          break;
        }
      }
    }
    return 0;
  } catch (const UsageError& e) {
    std::cerr << "formation_sweep ensemble: " << io::Printable(e.what()) << "\n";
    return 2;
  } catch (const io::ScenarioError& e) {
    std::cerr << "formation_sweep ensemble: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "formation_sweep ensemble: " << io::Printable(e.what()) << "\n";
    return 1;
  }
}

}  // namespace formation::sweep
