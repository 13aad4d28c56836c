// Private to formation_spy: the field lists of the project types, in IDL
// order (idl/formation.idl), shared by the JSON codec (codec.cpp) and the
// JSON Schemas (schema.cpp) so both describe the same encoding. Each macro
// takes a macro X(field) and applies it to every scalar / string field; the
// sequences are named separately (their element type has its own list).
#pragma once

#include <cstddef>

// clang-format off
#define FS_ROBOT_POSE(X) \
  X(robot_id) \
  X(active) \
  X(x_m) \
  X(y_m) \
  X(theta_rad) \
  X(v_mps) \
  X(omega_radps)
#define FS_RELAYED_STATE(X) \
  X(robot_id) \
  X(step) \
  X(nav_x_m) \
  X(nav_y_m) \
  X(nav_vx_mps) \
  X(nav_vy_mps)
// WorldTick: the scalars, then the "robots" and "relayed" sequences.
#define FS_WORLD_TICK_SCALARS(X) \
  X(step) \
  X(time_s)
#define FS_ROBOT_OUTPUT(X) \
  X(robot_id) \
  X(step) \
  X(time_s) \
  X(nav_x_m) \
  X(nav_y_m) \
  X(nav_vx_mps) \
  X(nav_vy_mps) \
  X(centre_x_m) \
  X(centre_y_m) \
  X(centre_vx_mps) \
  X(centre_vy_mps) \
  X(waypoint_index) \
  X(zone_phase) \
  X(mode) \
  X(ref_x_m) \
  X(ref_y_m) \
  X(ref_theta_rad) \
  X(rho_e_m) \
  X(phi_e_rad) \
  X(theta_e_rad) \
  X(tau_left_Nm) \
  X(tau_right_Nm) \
  X(inside_mask) \
  X(batch_started)
#define FS_OBSTACLE(X) \
  X(id) \
  X(shape) \
  X(centre_x_m) \
  X(centre_y_m) \
  X(half_x_m) \
  X(half_y_m) \
  X(radius_m) \
  X(influence_m)
#define FS_WAYPOINT(X) \
  X(x_m) \
  X(y_m)
// Mission: the head fields, then the "waypoints" sequence, then the tail.
#define FS_MISSION_HEAD(X) \
  X(valid_from_step) \
  X(alpha_m) \
  X(k_sk) \
  X(k_r) \
  X(law_kind) \
  X(force_x_N) \
  X(force_y_N) \
  X(amplitude_N) \
  X(length_m) \
  X(waypoint_gain_Npm) \
  X(max_force_N) \
  X(waypoint_tolerance_m)
#define FS_MISSION_TAIL(X) \
  X(centre_x0_m) \
  X(centre_y0_m)
#define FS_READY(X) \
  X(node) \
  X(robot_id) \
  X(pid) \
  X(role)
// clang-format on

namespace formation::spy::fields {

// The sequence bounds of the IDL (sequence<T, N>).
inline constexpr std::size_t kWorldTickRobots = 1024;   ///< WorldTick.robots
inline constexpr std::size_t kWorldTickRelayed = 1024;  ///< WorldTick.relayed
inline constexpr std::size_t kObstacles = 16;           ///< ObstacleSet.obstacles
inline constexpr std::size_t kWaypoints = 256;          ///< Mission.waypoints

}  // namespace formation::spy::fields
