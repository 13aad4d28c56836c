name: swarm_alpha3
description: >
  Swarming at alpha = 3 m (paper Section III.C): f_cv = (8, 24 sin(x_cv / 4)),
  centre from (4, 5), agents at (5, 5), (2, 4), (4, 4), (5, 1), gains 100 and
  1000 as in [7]. The centre's x-speed tends to 8 / (B + k_d) = 0.8 m/s. Robot
  4 leaves midway (10 s) and the rest form a triangle (r* = 3.034 m).
kind: navigation
duration_s: 20.0
sample_time_s: 0.01
substeps: 5
formation: {alpha_m: 3.0, k_sk: 100.0, k_r: 1000.0}
centre:
  position_m: [4.0, 5.0]
  law: {kind: sinusoidal, force_N: [8.0, 0.0], amplitude_N: 24.0, length_m: 4.0}
robots:
  - {id: 1, position_m: [5.0, 5.0]}
  - {id: 2, position_m: [2.0, 4.0]}
  - {id: 3, position_m: [4.0, 4.0]}
  - {id: 4, position_m: [5.0, 1.0]}
faults:
  - {robot_id: 4, time_s: 10.0, kind: leave}
