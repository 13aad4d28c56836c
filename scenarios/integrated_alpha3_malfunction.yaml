name: integrated_alpha3_malfunction
description: >
  Paper Section V with a robot malfunction: the integrated alpha = 3 system
  (20 s hold, 3 s batches of 10 waypoints) about a fixed centre (4, 5),
  so that the re-formed shape is exactly the regular polygon of the force
  balance (a swarming formation is skewed by the drag its agents carry);
  robot 4 leaves at 50 s and the other three re-form a triangle
  (r* = 3.034 m). Agent speed limited to 1.5 m/s as in
  integrated_alpha3_obstacle.yaml.
kind: integrated
duration_s: 120.0
sample_time_s: 0.01
substeps: 5
agent: {max_speed_mps: 1.5}
formation: {alpha_m: 3.0, k_sk: 100.0, k_r: 1000.0}
centre:
  position_m: [4.0, 5.0]
  law: {kind: none}
robots:
  - {id: 1, position_m: [5.0, 5.0], heading_rad: 0.0}
  - {id: 2, position_m: [2.0, 4.0], heading_rad: 0.0}
  - {id: 3, position_m: [4.0, 4.0], heading_rad: 0.0}
  - {id: 4, position_m: [5.0, 1.0], heading_rad: 0.0}
faults:
  - {robot_id: 4, time_s: 50.0, kind: leave}
schedule: {hold_s: 20.0, batch_s: 3.0, generation_s: 1.0, waypoint_period_s: 0.1}
