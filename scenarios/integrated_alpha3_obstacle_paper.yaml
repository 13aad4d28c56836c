name: integrated_alpha3_obstacle_paper
description: >
  Paper Section V (Figs. 7-9): the three layers together at alpha = 3 m with
  an obstacle, 0.01 s sample time, a 20 s hold for the heading controllers,
  then 3 s batches (1 s of navigation as 10 waypoints, 2 s to catch up).
  The alpha = 1 obstacle of Fig. 4 cannot be reused (robot 1 would start
  inside it), so its geometry is scaled by alpha: rectangle at (16, 19.4)
  with half sides (3, 3) and r_a = 3 m. The centre force is the Fig. 4
  force scaled by alpha, (6, 6) N. Gains 100 / 1000 as in [7].
  This file runs the scheme as printed (no agent speed limit, f^FC frozen
  at entry, k_OA = 1, stop-and-go batches, unlimited wheel torque) for
  comparison with integrated_alpha3_obstacle.yaml. What happens is not a
  stall: agents reach the obstacle's boundary, where the 1/r^3 avoidance
  field (clamped only at r = 0.02 m) throws them off at thousands of m/s,
  and the robots, lagging their agents, cut into the obstacle (clearance
  about -1.3 m).
kind: integrated
duration_s: 180.0
sample_time_s: 0.01
substeps: 5
formation: {alpha_m: 3.0, k_sk: 100.0, k_r: 1000.0}
avoidance: {k_oa: 1.0, tau_per_m: 0.05, k_p: 3.3}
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
schedule: {hold_s: 20.0, batch_s: 3.0, generation_s: 1.0, waypoint_period_s: 0.1}
