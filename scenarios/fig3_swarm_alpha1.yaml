name: fig3_swarm_alpha1
description: >
  Paper Fig. 3: swarming at alpha = 1 m. The centre starts at (1, 1) and is
  driven by f_y = 4 sin(x_cv). The paper does not give f_x for alpha = 1; we
  use 8/3 N. This is a free choice: it does NOT keep the alpha = 3 ratio
  f_x / f_y-amplitude (8 / 24 = 1/3 would give 4/3 N here; 8/3 N gives 2/3),
  and the shape of the path (how many sine periods per metre of advance)
  depends on it. The paper gives no malfunction time ("midway"): robot 4 leaves at
  half the duration, 7.5 s, and the other three re-form a triangle
  (r* = 1.341 m).
kind: navigation
duration_s: 15.0
sample_time_s: 0.01
substeps: 5
formation: {alpha_m: 1.0}
centre:
  position_m: [1.0, 1.0]
  law: {kind: sinusoidal, force_N: [2.6666666666666665, 0.0], amplitude_N: 4.0, length_m: 1.0}
robots:
  - {id: 1, position_m: [0.0, 2.0]}
  - {id: 2, position_m: [1.0, 2.0]}
  - {id: 3, position_m: [2.0, 0.0]}
  - {id: 4, position_m: [0.0, 1.0]}
faults:
  - {robot_id: 4, time_s: 7.5, kind: leave}
