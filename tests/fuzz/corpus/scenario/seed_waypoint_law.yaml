name: seed_waypoint_law
kind: navigation
duration_s: 0.5
sample_time_s: 0.05
substeps: 2
formation: {alpha_m: 2.0, k_sk: auto, k_r: auto}
centre:
  position_m: [0.0, 0.0]
  velocity_mps: [0.1, 0.0]
  law: {kind: waypoints, gain_Npm: 2.0, max_force_N: 5.0, tolerance_m: 0.5, waypoints_m: [[1, 1], [2, 0], [3, -1]]}
obstacles:
  - {id: 7, shape: circle, centre_m: [2.0, 2.0], radius_m: 0.5, influence_m: 1.0}
  - {id: 8, shape: rectangle, centre_m: [-3.0, 0.0], half_extent_m: [0.5, 1.0], influence_m: 0.5}
robots:
  - {id: 0, position_m: [0.0, 2.0]}
  - {id: 5, position_m: [1.0, -2.0]}
  - {id: 9, position_m: [-1.0, 0.5]}
faults:
  - {robot_id: 5, time_s: 0.2, kind: leave}
output: {every_n_steps: 2, plots: false}
