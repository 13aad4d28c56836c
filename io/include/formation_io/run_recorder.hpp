// Writes a run, sample by sample, into a run directory: trajectory.csv,
// events.csv, metrics.json, scenario.yaml and status.json. The one recording
// path of the project: the single-process simulator, the world node and
// formation_spy rebuild record through it, so all three write the same bytes
// for the same run.
#pragma once

#include <nlohmann/json.hpp>

#include <functional>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "formation/contacts.hpp"
#include "formation/metrics.hpp"
#include "formation/scenario.hpp"
#include "formation/team.hpp"
#include "formation_io/run_directory.hpp"
#include "formation_io/trajectory_writer.hpp"

namespace formation::io {

/// Trajectory row of a navigation-only team member at t_s.
TrajectoryRow NavigationRow(const NavigationModel& model, double t_s, const TeamMember& member);
/// The same from a published navigation state, centre copy and zone phase
/// (what a robot's output carries).
TrajectoryRow NavigationRow(double t_s, const PeerState& nav, const Vec2& centre_m, int zone_phase);

/// Trajectory row of a robot at one sample (tracking and integrated runs).
TrajectoryRow RobotRow(double t_s, const MemberSample& sample);

/// The detail column of an event ("obstacle 3", "forward->heading", ...).
std::string EventDetail(const TeamEvent& event);

/// Name of a tracking mode as written in events ("forward", "reverse", "heading").
const char* ModeName(int mode);

/// A recorded state is not finite, or beyond kMaxStateMagnitude: the run
/// has diverged. RunRecorder throws it before writing the sample; the
/// program marks the run failed with what() (robot, step, quantity).
class DivergedRunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A sample of a run has no active robot left although the scenario has
/// samples to go (every robot left or was lost): the run did not record
/// what the scenario asked. RunRecorder throws it before recording that
/// sample; the program marks the run failed with what() (the time, the
/// sample, how much of the duration was recorded, the last robot to leave).
class EmptyTeamError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Largest magnitude of any recorded quantity (SI units: m, m/s, rad, rad/s,
/// N m) that a run may reach: 1e9 is a speed above that of light
/// (3.0e8 m/s), a position 2.6 times the Earth-Moon distance, a torque 1e8
/// times what a 10 kg robot's wheel motor gives. Nothing a scenario models
/// comes near; a state beyond it has diverged (docs/run_directory.md).
inline constexpr double kMaxStateMagnitude = 1e9;

/// The first quantity of `rows` (in row order, then column order) that is
/// not finite or beyond kMaxStateMagnitude, as the DivergedRunError message
/// for sample `step`; empty when every quantity is fine.
std::string FindDivergence(long long step, std::span<const TrajectoryRow> rows);

/// The "radio" block of metrics.json (docs/radio.md): the channel's
/// parameters, the robot ids, per-link N x N matrices (row = receiver,
/// column = sender, in the order of the ids) of delivered, out_of_range,
/// lost, stale and forgotten counts, and their totals (dropped = lost +
/// out_of_range).
nlohmann::json RadioMetricsJson(const RadioCounts& counts, const RadioParams& radio);

/// The scenario asked for `contacts: fail` and two bodies touched:
/// RunRecorder throws it after recording the sample and its contact
/// events; the program marks the run failed with what() (who, when, depth).
class ContactRunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The events.csv name and detail of a contact event ("contact",
/// "robot 3 depth 0.012 m"; "contact_end", "obstacle 1 max_depth 0.05 m
/// duration 1.2 s").
std::pair<std::string, std::string> ContactEventText(const ContactEvent& event);

/// The "contacts" block of metrics.json (docs/run_directory.md#contacts).
nlohmann::json ContactsJson(const ContactMonitor& contacts);

class RunRecorder {
 public:
  /// Opens the run directory and copies the scenario file into it.
  RunRecorder(const Scenario& scenario, const std::string& scenario_path,
              const std::filesystem::path& out_dir);

  /// Records sample `step`: one trajectory row per active robot (ascending
  /// id) when the step is due for output, and the metrics of the navigation
  /// team about the first active robot's centre copy. Navigation runs record
  /// through this directly. Throws DivergedRunError, recording nothing of
  /// the sample, when a quantity of `rows` has diverged (FindDivergence),
  /// and EmptyTeamError when `team` is empty (no active robot).
  void AddSample(long long step, std::span<const TrajectoryRow> rows,
                 std::span<const PeerState> team);

  /// Records sample `step` of a robot team (tracking and integrated runs):
  /// what every active robot saw and did (ascending id), as StepRobotTeam
  /// returns it — the trajectory rows, the run metrics and the tracking
  /// metrics (written under "tracking" by Finish), then the contacts of the
  /// robots' bodies at this sample (contact events after the sample's
  /// others; with `contacts: fail` the first one throws ContactRunError).
  /// No allocation per step.
  void RecordRobotSample(long long step, std::span<const MemberSample> samples);

  /// Records the events of a sample, in order.
  void RecordEvents(std::span<const TeamEvent> events);

  /// Waits until the trajectory rows recorded so far are written out (they
  /// are formatted on a thread of their own); a run's timing ends after it.
  void DrainTrajectory() { trajectory_.Drain(); }

  /// Records an event (robot left, zone entered or left, mode switch, ...).
  void AddEvent(double time_s, int robot_id, const std::string& event, const std::string& detail);
  /// Records a core event with its standard name and detail.
  void AddEvent(const TeamEvent& event);

  /// An extra top-level block of metrics.json (e.g. the DDS counters).
  void AddMetrics(const std::string& key, nlohmann::json value);

  /// The "timing" block: `wall_s`, the real-time factor (scenario duration
  /// over wall time), and any further keys in `more`.
  void AddTiming(double wall_s, nlohmann::json more = nlohmann::json::object());

  /// Writes metrics.json and commits the directory. Plots (if requested)
  /// are made before the commit by `plotter`, a command given the partial
  /// directory as its last argument; a failing plotter is reported, not fatal.
  void Finish(const std::string& plotter);

  /// Marks the run failed (status.json says why) and moves it to its final name.
  void Fail(const std::string& reason);

  const RunDirectory& directory() const { return dir_; }

  /// Called with every row written to trajectory.csv, at full precision
  /// and in the order written (the Python package keeps them as arrays).
  void SetRowObserver(std::function<void(const TrajectoryRow&)> observer) {
    row_observer_ = std::move(observer);
  }

 private:
  /// The execution-layer metrics, as the "tracking" block of metrics.json.
  nlohmann::json TrackingJson() const;

  const Scenario& scenario_;
  RunDirectory dir_;
  TrajectoryWriter trajectory_;  ///< on its own thread
  CsvFile events_;
  RunMetrics metrics_;
  TrackingMetrics tracking_;  ///< robot teams: fed by RecordRobotSample
  ContactMonitor contacts_;   ///< robot teams: the bodies' contacts
  std::vector<int> ids_;      ///< RecordRobotSample: ids of the sample's robots
  std::vector<ContactEvent> contact_events_;
  ScheduleSteps schedule_;           ///< the waypoint schedule in samples (batch ends)
  std::vector<TrajectoryRow> rows_;  ///< RecordRobotSample's buffers, sized once
  std::vector<PeerState> team_;
  std::vector<Vec2> positions_;
  std::vector<std::pair<std::string, nlohmann::json>> extra_metrics_;
  std::vector<PeerState> last_team_;
  /// Robot teams: the true robots at the last sample (position, velocity
  /// v (cos theta, sin theta)), for their end state
  std::vector<PeerState> last_robots_;
  Vec2 last_centre_m_ = Vec2::Zero();
  Vec2 last_centre_v_mps_ = Vec2::Zero();  ///< centre's velocity over the last sample
  double last_time_s_ = 0.0;
  long long samples_ = 0;
  std::string
      last_left_;  ///< the last robot_left event ("robot 3 at 60.47 s: ..."), for EmptyTeamError
  std::function<void(const TrajectoryRow&)> row_observer_;
};

/// The plotting command RunRecorder::Finish is given by default: the value of
/// the environment variable FORMATION_PLOTTER if set, else the project's
/// tools/plot_run.py under /usr/bin/python3, or "" (no plots) when the source
/// tree that holds the script is gone.
std::string DefaultPlotter();

}  // namespace formation::io
