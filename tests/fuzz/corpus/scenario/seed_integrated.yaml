kind: integrated
duration_s: 0.6
sample_time_s: 0.01
formation: {alpha_m: 3.0, k_sk: 100.0, k_r: 1000.0}
centre:
  position_m: [4.0, 5.0]
  law: {kind: constant, force_N: [6.0, 6.0]}
obstacles:
  - {id: 1, shape: rectangle, centre_m: [16.0, 19.4], half_extent_m: [3.0, 3.0], influence_m: 3.0}
robots:
  - {id: 1, position_m: [5.0, 5.0], heading_rad: 0.0}
  - {id: 2, position_m: [2.0, 4.0], heading_rad: 0.0}
schedule: {hold_s: 0.1, batch_s: 0.3, generation_s: 0.1, waypoint_period_s: 0.05}
