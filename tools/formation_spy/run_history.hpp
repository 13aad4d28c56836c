// The run's history as `formation_spy serve` keeps it for viewers that join
// late (docs/viewer.md, channel view/history): time series of the whole run
// so far, sampled from the bridge's view (scene_view.hpp) and thinned to a
// fixed memory bound. Plain data: no DDS, no threads, no I/O.
//
// Every sample holds the sim time, the formation's radius and gap errors
// (MeasureFormation), and per robot its position (the trail), and for the
// first `plot_robots` robots seen (the lowest ids of the first tick) also
// its speed, yaw rate, tracking errors and wheel torques. When the history holds more values than
// `max_values` allows, every second sample is dropped (the first one is
// always kept) and the spacing between samples doubles, so the history
// always spans the whole run with at most max_points samples.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "common.hpp"
#include "scene_view.hpp"

namespace formation::spy::scene {

struct HistoryParams {
  /// Bound on the numbers kept, every series together (a number is 8 bytes
  /// here and at most about 8 characters in the JSON message) [-]
  std::size_t max_values = 100000;
  /// Most samples kept, whatever the budget allows [-]
  std::size_t max_points = 4000;
  /// Fewest samples kept when many robots share the budget [-]
  std::size_t min_points = 32;
  /// Robots with speed, error and torque series (the first seen, in id
  /// order within a tick); every robot has a trail [-]
  int plot_robots = 16;
};

class RunHistory {
 public:
  explicit RunHistory(HistoryParams params = {});

  /// Samples the view at its latest tick: nothing if the view has no tick,
  /// the step did not advance, or the tick is less than spacing_s() after
  /// the last sample. A sim time before the last sample's (a new run on the
  /// domain) starts a new history. Returns whether a sample was added.
  bool Add(const RunView& v);

  /// view/history: {"t_s": [...], "radius_error_m": [...], "gap_error_rad":
  /// [...], "robots": [{"robot_id", "x_m", "y_m", and for plotted robots
  /// "v_mps", "omega_radps", "rho_e_m", "phi_e_rad", "theta_e_rad",
  /// "tau_left_Nm", "tau_right_Nm"}], "spacing_s", "thinned", "max_points"}
  /// (unknown values null; numbers rounded to 1e-4 of their unit).
  std::string ToText() const;
  /// The same, parsed (for tests).
  Json ToJson() const;

  std::size_t points() const { return t_s_.size(); }
  /// The numbers held, every series together (<= params.max_values, and
  /// never more than min_points samples' worth).
  std::size_t values() const;
  /// The most samples the budget allows for the robots seen so far.
  std::size_t capacity() const;
  /// Least sim time between two samples now [s] (0 until the first thinning).
  double spacing_s() const { return spacing_s_; }
  /// Times every second sample was dropped.
  int thinned() const { return thinned_; }
  /// Sim time of the first and the last sample [s] (0 if empty).
  double first_time_s() const { return t_s_.empty() ? 0.0 : t_s_.front(); }
  double last_time_s() const { return t_s_.empty() ? 0.0 : t_s_.back(); }
  /// Whether a sample was added since the last call (for publishing).
  bool TakeChanged();

 private:
  struct Series {
    bool plotted = false;          ///< has the speed, error and torque series
    std::vector<double> x_m, y_m;  ///< NaN: not active, or not in the tick
    std::vector<double> v_mps, omega_radps, rho_e_m, phi_e_rad, theta_e_rad, tau_left_Nm,
        tau_right_Nm;  ///< plotted robots only; NaN: no output yet
  };
  std::size_t ValuesPerPoint() const;
  void Clear();
  void Thin();  // drops every second sample

  HistoryParams params_;
  long long last_step_ = -1;
  double spacing_s_ = 0.0;
  int thinned_ = 0;
  bool changed_ = false;
  std::vector<double> t_s_, radius_error_m_, gap_error_rad_;
  std::map<int, Series> robots_;  ///< by robot id
};

/// JSON Schema of view/history.
std::string HistorySchema();

}  // namespace formation::spy::scene
