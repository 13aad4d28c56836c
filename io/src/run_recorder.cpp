#include "formation_io/run_recorder.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>

namespace formation::io {
namespace fs = std::filesystem;

RunRecorder::RunRecorder(const Scenario& scenario, const std::string& scenario_path,
                         const fs::path& out_dir)
    : scenario_(scenario),
      dir_(out_dir),
      trajectory_(dir_.File("trajectory.csv"), TrajectoryHeader()),
      events_(dir_.File("events.csv"), EventsHeader()) {
  fs::copy_file(scenario_path, dir_.File("scenario.yaml"), fs::copy_options::overwrite_existing);
  last_team_.reserve(scenario.robots.size());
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

void RunRecorder::AddSample(long long step, std::span<const TrajectoryRow> rows,
                            std::span<const PeerState> team) {
  const double t = static_cast<double>(step) * scenario_.navigation.sample_time_s;
  if (step % scenario_.output.every_n_steps == 0) {
    for (const TrajectoryRow& row : rows) trajectory_.WriteRow(row);
  }
  const Vec2 c = rows.empty() ? last_centre_m_ : rows.front().centre_p_m;
  metrics_.Add(scenario_.navigation, t, team, c);
  last_team_.assign(team.begin(), team.end());
  last_centre_m_ = c;
  last_time_s_ = t;
  ++samples_;
}

void RunRecorder::AddEvent(double time_s, int robot_id, const std::string& event,
                           const std::string& detail) {
  events_.WriteLine(EventLine(time_s, robot_id, event, detail));
}

void RunRecorder::AddMetrics(const std::string& key, const std::string& json_text) {
  extra_metrics_.emplace_back(key, json_text);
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
  auto finite_or_null = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
  nlohmann::json doc = {
      {"scenario", scenario_.name},
      {"kind", "see scenario.yaml"},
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
  doc.erase("kind");
  for (const auto& [key, text] : extra_metrics_) doc[key] = nlohmann::json::parse(text);
  dir_.WriteJson("metrics.json", doc);

  if (!plotter.empty() && scenario_.output.plots) {
    const std::string command = plotter + " '" + dir_.File("").string() + "'";
    if (std::system(command.c_str()) != 0) {
      std::cerr << "warning: plotting failed (" << command << "); the run itself is complete\n";
    }
  }
  dir_.Commit();
}

void RunRecorder::Fail(const std::string& reason) { dir_.Fail(reason); }

}  // namespace formation::io
