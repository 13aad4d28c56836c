#include "formation_io/run_recorder.hpp"

#include "formation_io/scenario_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>

namespace formation::io {
namespace fs = std::filesystem;

TrajectoryRow NavigationRow(const NavigationModel& model, double t_s, const TeamMember& m) {
  return NavigationRow(t_s, {m.robot_id, m.agent.p_m, m.agent.v_mps}, m.centre.p_m,
                       HighestZonePhase(model, m.agent));
}

TrajectoryRow NavigationRow(double t_s, const PeerState& nav, const Vec2& centre_m,
                            int zone_phase) {
  TrajectoryRow row;
  row.time_s = t_s;
  row.robot_id = nav.robot_id;
  row.nav_p_m = nav.p_m;
  row.nav_v_mps = nav.v_mps;
  row.centre_p_m = centre_m;
  row.zone_phase = zone_phase;
  return row;
}

TrajectoryRow RobotRow(double t_s, const MemberSample& s) {
  TrajectoryRow row;
  row.time_s = t_s;
  row.robot_id = s.robot_id;
  row.nav_p_m = s.nav.p_m;
  row.nav_v_mps = s.nav.v_mps;
  row.centre_p_m = s.centre_m;
  row.zone_phase = s.zone_phase;
  row.has_robot = true;
  row.x_m = s.pose.x_m;
  row.y_m = s.pose.y_m;
  row.theta_rad = s.pose.theta_rad;
  row.v_mps = s.pose.v_mps;
  row.omega_radps = s.pose.omega_radps;
  row.ref_x_m = s.out.reference.x_m;
  row.ref_y_m = s.out.reference.y_m;
  row.ref_theta_rad = s.out.reference.theta_rad;
  row.mode = static_cast<int>(s.out.tracking.mode);
  row.rho_e_m = s.out.tracking.rho_e_m;
  row.phi_e_rad = s.out.tracking.phi_e_rad;
  row.theta_e_rad = s.out.tracking.theta_e_rad;
  row.tau_left_Nm = s.out.tracking.torques.left_Nm;
  row.tau_right_Nm = s.out.tracking.torques.right_Nm;
  return row;
}

const char* ModeName(int mode) {
  switch (mode) {
    case 0:
      return "forward";
    case 1:
      return "reverse";
    case 2:
      return "heading";
  }
  return "?";
}

std::string EventDetail(const TeamEvent& e) {
  switch (e.kind) {
    case TeamEvent::Kind::kRobotLeft:
      return "scheduled";
    case TeamEvent::Kind::kZoneEntered:
    case TeamEvent::Kind::kZoneLeft:
      return "obstacle " + std::to_string(e.obstacle_id);
    case TeamEvent::Kind::kModeSwitch:
      return std::string(ModeName(e.from_mode)) + "->" + ModeName(e.to_mode);
    case TeamEvent::Kind::kBatchStart:
      return "";
  }
  return "";
}

namespace {

std::vector<int> RobotIds(const Scenario& scenario) {
  std::vector<int> ids;
  for (const RobotSpec& r : scenario.robots) ids.push_back(r.id);
  return ids;
}

nlohmann::json FiniteOrNull(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json();
}

}  // namespace

nlohmann::json RadioMetricsJson(const RadioCounts& counts, const RadioParams& radio) {
  const size_t n = counts.size();
  auto matrix = [n](const std::vector<long long>& m) {
    nlohmann::json rows = nlohmann::json::array();
    for (size_t i = 0; i < n; ++i) {
      rows.push_back(std::vector<long long>(m.begin() + static_cast<std::ptrdiff_t>(i * n),
                                            m.begin() + static_cast<std::ptrdiff_t>((i + 1) * n)));
    }
    return rows;
  };
  const long long lost = RadioCounts::Total(counts.lost);
  const long long out_of_range = RadioCounts::Total(counts.out_of_range);
  return {{"range_m", FiniteOrNull(radio.range_m)},  // null: unlimited
          {"loss_probability", radio.loss_probability},
          {"latency_samples", radio.latency_samples},
          {"seed", radio.seed},
          {"peer_timeout_s", radio.peer_timeout_s},
          {"robot_ids", counts.robot_ids},
          {"totals",
           {{"delivered", RadioCounts::Total(counts.delivered)},
            {"dropped", lost + out_of_range},
            {"lost", lost},
            {"out_of_range", out_of_range},
            {"stale", RadioCounts::Total(counts.stale)},
            {"forgotten", RadioCounts::Total(counts.forgotten)}}},
          {"links",
           {{"delivered", matrix(counts.delivered)},
            {"lost", matrix(counts.lost)},
            {"out_of_range", matrix(counts.out_of_range)},
            {"stale", matrix(counts.stale)},
            {"forgotten", matrix(counts.forgotten)}}}};
}

RunRecorder::RunRecorder(const Scenario& scenario, const std::string& scenario_path,
                         const fs::path& out_dir)
    : scenario_(scenario),
      dir_(out_dir),
      trajectory_(dir_.File("trajectory.csv"), TrajectoryHeader()),
      events_(dir_.File("events.csv"), EventsHeader()),
      tracking_(RobotIds(scenario)),
      // Navigation runs have no bodies: no monitor state (N^2 / 2 pairs) for them.
      contacts_(
          {scenario.FootprintRadius(), scenario.contacts.policy},
          scenario.kind == ScenarioKind::kNavigation ? std::vector<int>{} : RobotIds(scenario),
          scenario.navigation.obstacles, scenario.navigation.sample_time_s),
      schedule_(ToSteps(scenario.schedule, scenario.navigation.sample_time_s)) {
  // A scenario that extends another is written merged, so that the run's
  // scenario.yaml stands on its own; any other is copied verbatim.
  if (ScenarioExtends(scenario_path)) {
    WriteFileAtomically(dir_.File("scenario.yaml"),
                        "# " + scenario_path +
                            " with extends: resolved (formation_sim --print-scenario)\n" +
                            MergedScenarioText(scenario_path));
  } else {
    fs::copy_file(scenario_path, dir_.File("scenario.yaml"), fs::copy_options::overwrite_existing);
  }
  last_team_.reserve(scenario.robots.size());
  rows_.reserve(scenario.robots.size());
  team_.reserve(scenario.robots.size());
  positions_.reserve(scenario.robots.size());
  ids_.reserve(scenario.robots.size());
  // At most one contact event per pair and per robot-obstacle link a sample.
  const size_t n = scenario.kind == ScenarioKind::kNavigation ? 0 : scenario.robots.size();
  contact_events_.reserve(n * (n - 1) / 2 + n * scenario.navigation.obstacles.size());
  // obstacles.csv: the environment, so that plots need no YAML parser.
  CsvFile obstacles(dir_.File("obstacles.csv"),
                    "id,shape,centre_x_m,centre_y_m,half_x_m,half_y_m,radius_m,influence_m");
  for (const Obstacle& o : scenario.navigation.obstacles) {
    char line[256];
    std::snprintf(line, sizeof line, "%d,%s,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g", o.id,
                  o.shape == ObstacleShape::kCircle ? "circle" : "rectangle", o.centre_m.x(),
                  o.centre_m.y(), o.half_extent_m.x(), o.half_extent_m.y(), o.radius_m,
                  o.influence_m);
    obstacles.WriteLine(line);
  }
  obstacles.Close();
}

std::string DefaultPlotter() {
  if (const char* env = std::getenv("FORMATION_PLOTTER")) return env;
  const fs::path script = fs::path(FORMATION_SOURCE_DIR) / "tools/plot_run.py";
  if (fs::exists(script)) return "/usr/bin/python3 '" + script.string() + "'";
  return "";
}

std::string FindDivergence(long long step, std::span<const TrajectoryRow> rows) {
  for (const TrajectoryRow& r : rows) {
    const std::pair<const char*, double> nav[] = {
        {"nav_x_m", r.nav_p_m.x()},       {"nav_y_m", r.nav_p_m.y()},
        {"nav_vx_mps", r.nav_v_mps.x()},  {"nav_vy_mps", r.nav_v_mps.y()},
        {"centre_x_m", r.centre_p_m.x()}, {"centre_y_m", r.centre_p_m.y()}};
    const std::pair<const char*, double> robot[] = {{"x_m", r.x_m},
                                                    {"y_m", r.y_m},
                                                    {"theta_rad", r.theta_rad},
                                                    {"v_mps", r.v_mps},
                                                    {"omega_radps", r.omega_radps},
                                                    {"ref_x_m", r.ref_x_m},
                                                    {"ref_y_m", r.ref_y_m},
                                                    {"ref_theta_rad", r.ref_theta_rad},
                                                    {"rho_e_m", r.rho_e_m},
                                                    {"phi_e_rad", r.phi_e_rad},
                                                    {"theta_e_rad", r.theta_e_rad},
                                                    {"tau_left_Nm", r.tau_left_Nm},
                                                    {"tau_right_Nm", r.tau_right_Nm}};
    auto check = [&](std::span<const std::pair<const char*, double>> columns) -> std::string {
      for (const auto& [name, value] : columns) {
        if (std::isfinite(value) && std::abs(value) <= kMaxStateMagnitude) continue;
        char text[256];
        std::snprintf(text, sizeof text,
                      "the run diverged: robot %d, step %lld (t = %.10g s): %s = %.6g (%s)",
                      r.robot_id, step, r.time_s, name, value,
                      std::isfinite(value) ? "beyond 1e9 in SI units" : "not finite");
        return text;
      }
      return {};
    };
    std::string found = check(nav);
    if (found.empty() && r.has_robot) found = check(robot);
    if (!found.empty()) return found;
  }
  return {};
}

void RunRecorder::AddSample(long long step, std::span<const TrajectoryRow> rows,
                            std::span<const PeerState> team) {
  // A diverged state is never written: the files end at the last finite
  // sample and the program marks the run failed.
  if (std::string diverged = FindDivergence(step, rows); !diverged.empty()) {
    throw DivergedRunError(diverged);
  }
  const double t = static_cast<double>(step) * scenario_.navigation.sample_time_s;
  if (team.empty()) {
    char what[256];
    std::snprintf(what, sizeof what,
                  "the team became empty before the end: no active robot at t = %.10g s (sample "
                  "%lld of %lld), %.10g of %.10g s recorded",
                  t, step, scenario_.StepCount(), last_time_s_, scenario_.duration_s);
    throw EmptyTeamError(std::string(what) +
                         (last_left_.empty() ? "" : "; the last to leave: " + last_left_));
  }
  if (step % scenario_.output.every_n_steps == 0) {
    for (const TrajectoryRow& row : rows) {
      trajectory_.Write(row);
      if (row_observer_) row_observer_(row);
    }
  }
  const Vec2 c = rows.empty() ? last_centre_m_ : rows.front().centre_p_m;
  metrics_.Add(scenario_.navigation, t, team, c);
  // The centre's velocity over the last sample (the end state is measured
  // in the centre's frame); zero before a second sample.
  if (samples_ > 0 && t > last_time_s_)
    last_centre_v_mps_ = (c - last_centre_m_) / (t - last_time_s_);
  last_team_.assign(team.begin(), team.end());
  last_centre_m_ = c;
  last_time_s_ = t;
  ++samples_;
}

void RunRecorder::RecordRobotSample(long long step, std::span<const MemberSample> samples) {
  const double dt = scenario_.navigation.sample_time_s;
  // A batch ends where the next sample is the first of a batch.
  const SchedulePosition next = LocateStep(schedule_, step + 1);
  const bool batch_end =
      scenario_.kind == ScenarioKind::kIntegrated && next.j == 0 && next.batch >= 0;
  rows_.clear();
  team_.clear();
  positions_.clear();
  ids_.clear();
  for (const MemberSample& s : samples) {
    rows_.push_back(RobotRow(static_cast<double>(step) * dt, s));
    team_.push_back(s.nav);
    positions_.push_back(Vec2(s.pose.x_m, s.pose.y_m));
    ids_.push_back(s.robot_id);
    // The limits of the robots as they are (the plant), which a wheel meets.
    tracking_.Add(s.robot_id, s.pose, s.out.reference, s.out.tracking, scenario_.Plant(), dt,
                  batch_end);
  }
  tracking_.AddTeam(positions_, scenario_.navigation.obstacles);
  last_robots_.clear();
  for (const MemberSample& s : samples) {
    last_robots_.push_back(
        {s.robot_id, Vec2(s.pose.x_m, s.pose.y_m),
         s.pose.v_mps * Vec2(std::cos(s.pose.theta_rad), std::sin(s.pose.theta_rad))});
  }
  AddSample(step, rows_, team_);
  // The bodies: contacts of this sample, after its other events.
  contact_events_.clear();
  contacts_.Add(step, ids_, positions_, contact_events_);
  const ContactEvent* first = nullptr;
  for (const ContactEvent& e : contact_events_) {
    const auto [name, detail] = ContactEventText(e);
    AddEvent(static_cast<double>(e.step) * dt, e.robot_id, name, detail);
    if (!first && e.kind == ContactEvent::Kind::kBegin) first = &e;
  }
  if (first && scenario_.contacts.policy == ContactPolicy::kFail) {
    const std::string with = first->other_robot_id >= 0
                                 ? "robot " + std::to_string(first->other_robot_id)
                                 : "obstacle " + std::to_string(first->obstacle_id);
    throw ContactRunError(
        "contact (contacts: fail): robot " + std::to_string(first->robot_id) + " and " + with +
        " at t = " + FormatNumber(static_cast<double>(step) * dt) + " s (step " +
        std::to_string(step) + "), depth " + FormatNumber(first->depth_m) +
        " m with footprint radius " + FormatNumber(contacts_.spec().footprint_radius_m) + " m");
  }
}

std::pair<std::string, std::string> ContactEventText(const ContactEvent& e) {
  const std::string with = e.other_robot_id >= 0 ? "robot " + std::to_string(e.other_robot_id)
                                                 : "obstacle " + std::to_string(e.obstacle_id);
  if (e.kind == ContactEvent::Kind::kBegin) {
    return {"contact", with + " depth " + FormatNumber(e.depth_m) + " m"};
  }
  return {"contact_end", with + " max_depth " + FormatNumber(e.depth_m) + " m duration " +
                             FormatNumber(e.duration_s) + " s"};
}

nlohmann::json ContactsJson(const ContactMonitor& c) {
  auto finite_or_null = [](double x) {
    return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json();
  };
  nlohmann::json pairs = nlohmann::json::array();
  for (const PairContactStats& p : c.pairs()) {
    pairs.push_back({{"robots", {p.robot_a, p.robot_b}},
                     {"min_separation_m", finite_or_null(p.min_gap_m)},
                     {"contacts", p.contacts},
                     {"time_in_contact_s", p.time_in_contact_s}});
  }
  nlohmann::json robots = nlohmann::json::array();
  for (const RobotContactStats& r : c.robots()) {
    robots.push_back({{"robot_id", r.robot_id},
                      {"contacts", r.contacts},
                      {"time_in_contact_s", r.time_in_contact_s},
                      {"min_obstacle_clearance_m", finite_or_null(r.min_obstacle_gap_m)}});
  }
  return {{"footprint_radius_m", c.spec().footprint_radius_m},
          {"policy", c.spec().policy == ContactPolicy::kFail ? "fail" : "record"},
          {"contacts", c.contacts()},
          {"time_in_contact_s", c.time_in_contact_s()},
          {"min_separation_m", finite_or_null(c.min_gap_m())},
          {"min_obstacle_clearance_m", finite_or_null(c.min_obstacle_gap_m())},
          {"pairs", pairs},
          {"robots", robots}};
}

void RunRecorder::RecordEvents(std::span<const TeamEvent> events) {
  for (const TeamEvent& e : events) AddEvent(e);
}

void RunRecorder::AddEvent(double time_s, int robot_id, const std::string& event,
                           const std::string& detail) {
  events_.WriteLine(EventLine(time_s, robot_id, event, detail));
  if (event == "robot_left") {
    char at[64];
    std::snprintf(at, sizeof at, " at %.10g s", time_s);
    last_left_ =
        "robot " + std::to_string(robot_id) + at + (detail.empty() ? "" : " (" + detail + ")");
  }
}

void RunRecorder::AddEvent(const TeamEvent& e) {
  AddEvent(static_cast<double>(e.step) * scenario_.navigation.sample_time_s, e.robot_id,
           EventName(e.kind), EventDetail(e));
}

nlohmann::json RunRecorder::TrackingJson() const {
  const TrackingMetrics& metrics = tracking_;
  nlohmann::json robots = nlohmann::json::array();
  for (const RobotTrackingStats& r : metrics.robots()) {
    nlohmann::json modes = nlohmann::json::object();
    for (int mode = 0; mode < 3; ++mode) {
      const ModeErrorStats& m = r.by_mode[static_cast<size_t>(mode)];
      if (m.samples == 0) continue;
      const Eigen::Vector3d rms = m.Rms();
      modes[ModeName(mode)] = {{"samples", m.samples},           {"rms_rho_e_m", rms[0]},
                               {"rms_phi_e_rad", rms[1]},        {"rms_theta_e_rad", rms[2]},
                               {"max_rho_e_m", m.max_abs[0]},    {"max_phi_e_rad", m.max_abs[1]},
                               {"max_theta_e_rad", m.max_abs[2]}};
    }
    robots.push_back({{"robot_id", r.robot_id},
                      {"modes", modes},
                      {"mode_switches", r.mode_switches},
                      {"peak_torque_Nm", r.peak_torque_Nm},
                      {"saturated_s", r.saturated_s},
                      {"torque_saturated_s", {r.torque_saturated_s[0], r.torque_saturated_s[1]}},
                      {"max_torque_excess_Nm", r.max_torque_excess_Nm},
                      {"max_speed_mps", r.max_speed_mps},
                      {"max_turn_rate_radps", r.max_turn_rate_radps},
                      {"max_batch_end_position_error_m", r.max_batch_end_error_m},
                      {"final_position_error_m", r.final_position_error_m}});
  }
  nlohmann::json doc = {
      {"robots", robots},
      {"min_robot_distance_m", FiniteOrNull(metrics.min_robot_distance_m())},
      {"min_robot_obstacle_clearance_m", FiniteOrNull(metrics.min_robot_clearance_m())}};
  // The true robots' formation at the last sample (the "formation" block
  // measures the navigation agents).
  const std::span<const Vec2> final_positions = metrics.final_positions();
  if (!final_positions.empty()) {
    std::vector<PeerState> robots_now;
    for (size_t i = 0; i < final_positions.size(); ++i) {
      robots_now.push_back({static_cast<int>(i), final_positions[i], Vec2::Zero()});
    }
    // About the robots' own centroid: the navigation layer (and its centre)
    // runs up to a batch ahead of the robots, and the centroid of a regular
    // polygon is its centre.
    Vec2 centroid = Vec2::Zero();
    for (const Vec2& p : final_positions) centroid += p;
    centroid /= static_cast<double>(final_positions.size());
    std::vector<double> scratch;
    const FormationShape shape =
        MeasureShape(scenario_.navigation.formation, scenario_.navigation.agent.charge_C,
                     robots_now, centroid, scratch);
    doc["robot_formation"] = {
        {"robots", robots_now.size()},
        {"predicted_radius_m", shape.predicted_radius_m},
        {"max_radius_error_m", shape.max_radius_error_m},
        {"max_gap_error_deg", shape.max_gap_error_rad * 180.0 / std::numbers::pi}};
    // What the robots settled into (docs/model.md#end-states), about
    // their centroid moving at their mean velocity.
    if (last_robots_.size() == final_positions.size()) {
      Vec2 centroid_v = Vec2::Zero();
      for (const PeerState& p : last_robots_) centroid_v += p.v_mps;
      centroid_v /= static_cast<double>(last_robots_.size());
      const EndState end =
          ClassifyTeamEndState(scenario_.navigation.formation, scenario_.navigation.agent.charge_C,
                               scenario_.navigation.obstacles, last_robots_, centroid, centroid_v);
      doc["robot_formation"]["end_state"] = {
          {"kind", EndStateName(end.kind)},
          {"straggler_robots", end.straggler_robots},
          {"trapped_robots", end.trapped_robots},
          {"max_relative_speed_mps", end.max_relative_speed_mps}};
    }
  }
  return doc;
}

void RunRecorder::AddMetrics(const std::string& key, nlohmann::json value) {
  extra_metrics_.emplace_back(key, std::move(value));
}

void RunRecorder::AddTiming(double wall_s, nlohmann::json more) {
  more["wall_s"] = wall_s;
  more["real_time_factor"] = scenario_.duration_s / std::max(wall_s, 1e-9);
  AddMetrics("timing", std::move(more));
}

void RunRecorder::Finish(const std::string& plotter) {
  trajectory_.Close();
  events_.Close();

  const FormationShape& shape = metrics_.last_shape();
  nlohmann::json robots = nlohmann::json::array();
  for (const PeerState& p : last_team_) {
    robots.push_back({{"robot_id", p.robot_id},
                      {"final_radius_m", (p.p_m - last_centre_m_).norm()},
                      {"predicted_radius_m", shape.predicted_radius_m}});
  }
  auto finite_or_null = FiniteOrNull;
  nlohmann::json doc = {
      {"scenario", scenario_.name},
      {"kind", KindName(scenario_.kind)},
      {"laws",
       {{"navigation", scenario_.navigation_law.name},
        {"tracking", scenario_.tracking_controller.name}}},
      {"duration_s", last_time_s_},
      {"samples", samples_},
      {"formation",
       {{"active_robots", metrics_.last_team_size()},
        {"alpha_m", scenario_.navigation.formation.alpha_m},
        {"predicted_radius_m", shape.predicted_radius_m},
        {"max_radius_error_m", shape.max_radius_error_m},
        {"max_gap_error_deg", shape.max_gap_error_rad * 180.0 / std::numbers::pi},
        {"converged_since_s", metrics_.converged_since_s() >= 0.0
                                  ? nlohmann::json(metrics_.converged_since_s())
                                  : nlohmann::json()},
        {"robots", robots}}},
      {"min_inter_robot_distance_m", finite_or_null(metrics_.min_pair_distance_m())},
      {"min_obstacle_clearance_m", finite_or_null(metrics_.min_obstacle_clearance_m())},
  };
  if (scenario_.kind == ScenarioKind::kNavigation) {
    // What the team settled into (docs/model.md, "End states").
    const EndState end =
        ClassifyEndState(scenario_.navigation.formation, scenario_.navigation.agent.charge_C,
                         last_team_, last_centre_m_, last_centre_v_mps_);
    doc["end_state"] = {
        {"kind", EndStateName(end.kind)},
        {"trapped_robots", end.trapped_robots},
        {"ring_size", end.ring_size},
        {"predicted_ring_radius_m", end.predicted_ring_radius_m},
        {"max_ring_radius_error_m", end.max_ring_radius_error_m},
        {"max_ring_gap_error_deg", end.max_ring_gap_error_rad * 180.0 / std::numbers::pi},
        {"max_relative_speed_mps", end.max_relative_speed_mps}};
  }
  if (scenario_.kind != ScenarioKind::kNavigation) {
    doc["tracking"] = TrackingJson();
    doc["contacts"] = ContactsJson(contacts_);
  }
  for (const auto& [key, value] : extra_metrics_) doc[key] = value;
  dir_.WriteJson("metrics.json", doc);

  if (!plotter.empty() && scenario_.output.plots) {
    const std::string command = plotter + " '" + dir_.File("").string() + "' >/dev/null";
    if (std::system(command.c_str()) != 0) {
      std::cerr << "warning: plotting failed (" << command << "); the run itself is complete\n";
    }
  }
  dir_.Commit();
}

void RunRecorder::Fail(const std::string& reason) {
  // Write out what was recorded before the directory gets its final name,
  // so that a failed run's files stop changing once status.json is there.
  try {
    trajectory_.Close();
    events_.Close();
  } catch (const std::exception&) {
    // The run fails anyway; status.json gives the reason that counts.
  }
  dir_.Fail(reason);
}

}  // namespace formation::io
