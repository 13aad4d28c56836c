name: integrated_alpha3_obstacle
description: >
  Paper Section V (Figs. 7-9): the three layers together at alpha = 3 m with
  an obstacle, 0.01 s sample time, a 20 s hold for the heading controllers,
  then 3 s batches (1 s of navigation as 10 waypoints, 2 s to catch up).
  The alpha = 1 obstacle of Fig. 4 cannot be reused (robot 1 would start
  inside it), so its geometry is scaled by alpha: rectangle at (16, 19.4)
  with half sides (3, 3) and r_a = 3 m. The centre force is the Fig. 4
  force scaled by alpha, (6, 6) N. Gains 100 / 1000 as in [7].
  This is the repaired scheme; integrated_alpha3_obstacle_paper.yaml runs
  it as printed (there the robots cut into the obstacle and the avoidance
  field throws agents off at thousands of m/s). Repairs, each a key below
  (docs/paper_vs_repaired.md shows what each one changes):
  agent speed limited to 1.5 m/s and the force frozen at zone entry is
  (B + k_d) p' instead of f^FC (navigation);
  k_OA = 27 = alpha^3, so that the rotating field keeps its Fig. 4 strength
  relative to the entry force at the scaled geometry (its (1/r - 1/r_a)/r^2
  shape scales as alpha^-3);
  the batches join continuously (schedule.join: continuous: the reference
  starts from the robot's actual motion and never stops) on a quintic
  curve (schedule.curve: quintic: the turn rate is continuous at every
  waypoint);
  the reference is governed (schedule.governor_torque_fraction: 0.8): a
  virtual copy of the robot with 80 % of its wheel torque follows the curve
  with the same tracker, restarting from the robot at every reset, and the
  robot tracks its motion, which it can always follow with 20 % in reserve;
  a 2 s mode dwell and a 0.5 direction hysteresis in the tracker;
  a boundary layer (0.02, 0.012) at least p dt/(1 - q dt) wide, which
  removes the sampled sgn chattering of the torque;
  wheel motors with a torque limit and a DC-motor line (robot.actuator,
  defaults of docs/tracking.md section 14).
kind: integrated
duration_s: 180.0
sample_time_s: 0.01
substeps: 5
formation: {alpha_m: 3.0, k_sk: 100.0, k_r: 1000.0}
agent: {max_speed_mps: 1.5}
avoidance: {k_oa: 27.0, tau_per_m: 0.05, k_p: 3.3, entry_force: damping}
centre:
  position_m: [4.0, 5.0]
  law: {kind: constant, force_N: [6.0, 6.0]}
obstacles:
  - {id: 1, shape: rectangle, centre_m: [16.0, 19.4], half_extent_m: [3.0, 3.0], influence_m: 3.0}
robots:
  - {id: 1, position_m: [5.0, 5.0], heading_rad: 0.0}
  - {id: 2, position_m: [2.0, 4.0], heading_rad: 0.0}
  - {id: 3, position_m: [4.0, 4.0], heading_rad: 0.0}
  - {id: 4, position_m: [5.0, 1.0], heading_rad: 0.0}
schedule: {hold_s: 20.0, batch_s: 3.0, generation_s: 1.0, waypoint_period_s: 0.1, join: continuous, curve: quintic, governor_torque_fraction: 0.8}
tracking: {mode_dwell_s: 2.0, direction_hysteresis: 0.5, boundary_layer: [0.02, 0.012]}
robot: {actuator: {kind: dc_motor}}
