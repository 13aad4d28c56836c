// The derived channels of `formation_spy serve` (docs/viewer.md): what the
// bridge knows of a run (latest tick, latest output of every robot,
// obstacles, mission) and the messages made from it — the page's compact
// view/state and Foxglove's well-known scene schemas (foxglove.SceneUpdate,
// foxglove.FrameTransforms). Plain data and functions: no DDS, no threads.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "common.hpp"
#include "formation.h"

namespace formation::spy::scene {

/// What the bridge concluded about a robot.
enum class RobotStatus {
  kActive,  ///< listed active in the latest tick
  kLeft,    ///< the world made it inactive (a scheduled malfunction)
  kLost,    ///< its process is gone mid-run: its output writer lost liveliness and the
            ///< world went on without it, or its output was disposed while the world
            ///< still listed it active and waited for its answer
};
const char* StatusName(RobotStatus s);

struct RobotView {
  int robot_id = 0;
  bool in_tick = false;  ///< listed in the latest tick
  formation_msgs_RobotPose pose{};
  bool has_output = false;
  formation_msgs_RobotOutput output{};  ///< its latest output
  bool output_alive = false;            ///< its robot_output instance is alive
  RobotStatus status = RobotStatus::kActive;
  bool in_contact = false;  ///< its footprint overlaps a robot's or an obstacle (latest tick)
  long long lost_pending_step = -1;  ///< writer lost liveliness at this tick; lost once a
                                     ///< later tick comes (-1: none)
};

/// The latest state of a run, as seen on its topics.
struct RunView {
  bool has_tick = false;
  long long step = -1;
  double time_s = 0.0;
  std::map<int, RobotView> robots;  ///< by robot id
  bool has_obstacles = false;
  std::vector<formation_msgs_Obstacle> obstacles;
  bool has_mission = false;
  formation_msgs_Mission mission{};                ///< sequences not kept: see waypoints
  std::vector<std::array<double, 2>> waypoints;    ///< [m]
  double charge_C = 1.0;                           ///< agent charge q [C] (scenario, default 1)
  double r_star_m = 0.0;                           ///< predicted radius r*, 0 if unknown [m]
  std::vector<std::array<double, 2>> centre_path;  ///< decimated centre positions [m]
  double real_time_factor = 0.0;  ///< sim seconds per wall second, last ~1 s (0: unknown)
  std::string world = "waiting";  ///< "waiting", "running", "gone"
  long long rejected = 0;         ///< samples rejected by the transport checks
  /// Radius of every robot's footprint disc (the scenario's; 0 without
  /// --scenario: no bodies drawn, no contacts) [m]
  double footprint_radius_m = 0.0;
  int contacts_now = 0;  ///< overlapping pairs and robot-obstacle overlaps in the latest tick
};

/// Applies a tick: poses, membership. A robot the world makes inactive is
/// marked left if its output was still alive and no liveliness loss was
/// pending, lost otherwise; a pending liveliness loss (WriterLost) becomes
/// lost once a later tick shows the run went on.
void ApplyTick(RunView& v, const formation_msgs_WorldTick& tick);
/// Marks the robots of the latest tick whose footprints overlap another
/// active robot's or an obstacle (core FootprintGap / FootprintClearance,
/// the world's measure); nothing without a footprint. ApplyTick and
/// ApplyObstacles call it.
void UpdateContacts(RunView& v);
/// Applies a valid robot output.
void ApplyOutput(RunView& v, const formation_msgs_RobotOutput& out);
/// The robot's output instance is no longer alive (disposed / no writers):
/// lost if the latest tick lists it active and the world is still waiting
/// for an answer it never gave (its last output is older than the tick).
void OutputGone(RunView& v, int robot_id);
/// The robot's output writer lost liveliness (it stopped writing for a
/// lease: killed, frozen, or simply done, as every writer at the end of a
/// replay): lost once a later tick shows that the run went on.
void WriterLost(RunView& v, int robot_id);
/// Applies the mission and recomputes r* (core EquilibriumRadius with
/// v.charge_C and the number of robots active in the latest tick).
void ApplyMission(RunView& v, const formation_msgs_Mission& m);
/// r* of the mission's formation for the robots active in the latest tick
/// (0 without a mission or with fewer than two).
void UpdateRStar(RunView& v);
void ApplyObstacles(RunView& v, const formation_msgs_ObstacleSet& s);
/// The formation centre: mean of the live robots' centre estimates. False
/// if no robot has answered yet.
bool Centre(const RunView& v, double& x_m, double& y_m);
/// Appends the centre to centre_path if it moved more than `spacing_m`
/// since the last point; keeps at most `max_points` (halving when full).
/// Returns whether the path changed.
bool ExtendCentrePath(RunView& v, double spacing_m, std::size_t max_points);

/// How far the navigation agents are from the regular polygon of radius r*
/// about the centre (core MeasureShape, the measure of metrics.json's
/// `formation`): the agents of the robots active in the latest tick that
/// have answered, about Centre(). `known` is false without r*, with fewer
/// than two such agents or without a centre.
struct FormationErrors {
  bool known = false;
  double radius_m = 0.0;  ///< max_k | |p_k - c| - r* | [m]
  double gap_rad = 0.0;   ///< max over neighbours of |gap - 2 pi / N| [rad]
};
FormationErrors MeasureFormation(const RunView& v);

/// view/state: the page's compact state (columnar robot arrays).
Json ViewStateJson(const RunView& v);
/// view/centre_path: {"points": [[x, y], ...]}.
Json CentrePathJson(const RunView& v);
/// scene/robots: a foxglove.SceneUpdate entity per robot (body, heading,
/// label), coloured by tracking mode / status; with a footprint radius, the
/// footprint to scale: a flat disc (red while in contact), its outline in
/// the robot's colour and a heading mark from the centre to the rim.
Json RobotsScene(const RunView& v);
/// scene/agents: navigation agents (spheres) and tracking references (arrows).
Json AgentsScene(const RunView& v);
/// scene/formation: centre, centre path, circle of radius r*, waypoints.
Json FormationScene(const RunView& v);
/// scene/obstacles: obstacles and their influence zones.
Json ObstaclesScene(const RunView& v);
/// tf: foxglove.FrameTransforms world -> robot_<id>.
Json Transforms(const RunView& v);

/// JSON Schemas of the derived channels.
std::string ViewStateSchema();
std::string CentrePathSchema();
std::string SceneUpdateSchema();
std::string FrameTransformsSchema();

/// The outline of an obstacle's influence zone (points at distance
/// influence_m from its boundary), counter-clockwise, closed implicitly.
std::vector<std::array<double, 2>> InfluenceOutline(const formation_msgs_Obstacle& o,
                                                    int points_per_quarter);

}  // namespace formation::spy::scene
