// The run directory: the contract every mode (single-process simulator,
// multi-process run, replay) writes. Layout and columns in
// docs/run_directory.md.
//
// Atomicity: files are written into "<dir>.partial" and the directory is
// renamed to "<dir>" by Commit(); a run that fails is renamed too, with
// status.json saying "failed" and why. A reader never sees a half-written
// run under the final name.
#pragma once

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "formation/types.hpp"

namespace formation::io {

/// One row of trajectory.csv: one robot at one sample.
struct TrajectoryRow {
  double time_s = 0.0;
  int robot_id = 0;
  // Navigation layer (always present).
  Vec2 nav_p_m = Vec2::Zero();
  Vec2 nav_v_mps = Vec2::Zero();
  Vec2 centre_p_m = Vec2::Zero();
  int zone_phase = 0;  ///< highest ZonePhase over the obstacles (0, 1, 2)
  // Execution layer (tracking and integrated runs only; empty columns otherwise).
  bool has_robot = false;
  double x_m = 0, y_m = 0, theta_rad = 0, v_mps = 0, omega_radps = 0;
  double ref_x_m = 0, ref_y_m = 0, ref_theta_rad = 0;
  int mode = 0;
  double rho_e_m = 0, phi_e_rad = 0, theta_e_rad = 0;
  double tau_left_Nm = 0, tau_right_Nm = 0;
};

/// A CSV file written through a large buffer with a fixed number format
/// (%.10g) so that equal doubles always print equal bytes.
class CsvFile {
 public:
  CsvFile() = default;
  CsvFile(const std::filesystem::path& path, const std::string& header);
  ~CsvFile();
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;
  CsvFile(CsvFile&& other) noexcept;
  CsvFile& operator=(CsvFile&& other) noexcept;

  void WriteRow(const TrajectoryRow& row);
  void WriteLine(const std::string& line);
  void Close();  ///< flushes and closes; throws on I/O error

 private:
  std::FILE* file_ = nullptr;
  std::filesystem::path path_;
};

/// Header line of trajectory.csv.
const std::string& TrajectoryHeader();
/// Header line of events.csv.
const std::string& EventsHeader();

/// A number as the run's CSV files write it (%.10g, shortest form).
std::string FormatNumber(double x);

/// Formats one events.csv line: time, robot, event name, detail.
std::string EventLine(double time_s, int robot_id, const std::string& event,
                      const std::string& detail);

class RunDirectory {
 public:
  /// Prepares "<final_dir>.partial" (removing a stale one). Refuses to
  /// replace an existing final_dir that is not a run directory.
  explicit RunDirectory(std::filesystem::path final_dir);
  ~RunDirectory();  ///< a run neither committed nor failed is marked failed
  RunDirectory(const RunDirectory&) = delete;
  RunDirectory& operator=(const RunDirectory&) = delete;

  /// Path of a file inside the (partial) directory.
  std::filesystem::path File(const std::string& name) const { return partial_ / name; }
  const std::filesystem::path& final_dir() const { return final_; }

  /// Writes a JSON document atomically (temporary file + rename).
  void WriteJson(const std::string& name, const nlohmann::json& doc) const;

  /// Marks the run complete and moves it to its final name.
  void Commit();
  /// Marks the run failed with a reason and moves it to its final name.
  void Fail(const std::string& reason);

 private:
  void Finish(const std::string& status, const std::string& reason);
  std::filesystem::path final_;
  std::filesystem::path partial_;
  bool finished_ = false;
};

/// Writes text to path atomically (temporary file in the same directory, then rename).
void WriteFileAtomically(const std::filesystem::path& path, const std::string& text);

/// An output (run directory, sweep directory, recording) that exists and
/// may not be replaced: the program's --force was not given. Programs exit
/// with code 2 (a usage error) on it.
class OutputExists : public std::runtime_error {
 public:
  explicit OutputExists(const std::filesystem::path& path);
};

/// The rule every program that writes a run or an output directory follows:
/// an existing `path` (file or directory, even empty) is refused with
/// OutputExists unless `force`; with `force` it is left for the writer to
/// replace (RunDirectory replaces a run directory only when the new run
/// ends). Nothing is created here.
void PrepareOutputDirectory(const std::filesystem::path& path, bool force);

/// The default output of a run of `scenario_path`: runs/<file stem>
/// (scenarios/fig2_n4_alpha1.yaml -> runs/fig2_n4_alpha1), whatever the
/// scenario's name: says. launch_scripts/run_scenario.sh uses the same rule.
std::filesystem::path DefaultRunDirectory(const std::filesystem::path& scenario_path);

}  // namespace formation::io
