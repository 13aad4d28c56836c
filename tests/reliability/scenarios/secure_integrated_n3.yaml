name: secure_integrated_n3
description: >
  Security tests (tests/reliability/security_test.sh): the three layers
  with an obstacle, three robots, 3 s (300 samples), so that every topic
  carries real data (mission with a constant centre force, one obstacle,
  ticks, outputs with torques) and a secure run stays short. Geometry and
  gains of integrated_alpha3_obstacle.yaml; a short hold and short batches.
kind: integrated
duration_s: 3.0
sample_time_s: 0.01
substeps: 5
formation: {alpha_m: 3.0, k_sk: 100.0, k_r: 1000.0}
agent: {max_speed_mps: 1.5}
avoidance: {k_oa: 1.0, tau_per_m: 0.05, k_p: 3.3, entry_force: damping}
centre:
  position_m: [4.0, 5.0]
  law: {kind: constant, force_N: [6.0, 6.0]}
obstacles:
  - {id: 1, shape: rectangle, centre_m: [9.0, 10.0], half_extent_m: [1.0, 1.0], influence_m: 3.0}
robots:
  - {id: 1, position_m: [5.0, 5.0], heading_rad: 0.0}
  - {id: 2, position_m: [2.0, 4.0], heading_rad: 0.0}
  - {id: 3, position_m: [4.0, 4.0], heading_rad: 0.0}
schedule: {hold_s: 0.5, batch_s: 1.0, generation_s: 0.4, waypoint_period_s: 0.1}
