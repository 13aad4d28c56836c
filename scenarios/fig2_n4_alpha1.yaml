name: fig2_n4_alpha1
description: >
  Paper Fig. 2 (right): four agents, alpha = 1 m, fixed centre at the origin,
  3 s. The paper does not give the initial positions for Fig. 2; we use the
  alpha = 1 swarming start of Section III.C. Expected: a square of radius
  r* = 1.439 m (force balance, not alpha) within about 1.3 s.
kind: navigation
duration_s: 3.0
sample_time_s: 0.01
substeps: 5
formation:
  alpha_m: 1.0      # k_sk and k_r default to the paper's scaling: 33.3, 111.1
centre:
  position_m: [0.0, 0.0]
  law: {kind: none}
robots:
  - {id: 1, position_m: [0.0, 2.0]}
  - {id: 2, position_m: [1.0, 2.0]}
  - {id: 3, position_m: [2.0, 0.0]}
  - {id: 4, position_m: [0.0, 1.0]}
