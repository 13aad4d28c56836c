name: integrated_alpha3_obstacle_safe
description: >
  The repaired integrated scenario (integrated_alpha3_obstacle.yaml, every
  repair as there) with a fifth robot at (6.5, 3), a team the repairs alone
  do not keep apart, and the barrier-certificate safety layer on
  (docs/safety.md): every navigation agent's acceleration is the nearest
  one that keeps each pair of agents 2 x 0.5 m (the footprints) + margin_m
  apart and each agent 0.5 m + margin_m off the obstacle, h' >= -gamma h.
  Not the paper. With `barrier: off` this file is the same team without the
  layer, the ablation of docs/safety.md.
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
  - {id: 5, position_m: [6.5, 3.0], heading_rad: 0.0}
schedule: {hold_s: 20.0, batch_s: 3.0, generation_s: 1.0, waypoint_period_s: 0.1, join: continuous, curve: quintic, governor_torque_fraction: 0.8}
tracking: {mode_dwell_s: 2.0, direction_hysteresis: 0.5, boundary_layer: [0.02, 0.012]}
robot: {actuator: {kind: dc_motor}}
safety: {barrier: on, gamma_per_s: 2.0, margin_m: 0.25}
