name: fig4_obstacle_alpha1
description: >
  Paper Fig. 4: obstacle avoidance at alpha = 1 m. Rectangle centred at
  (5, 5.8) with half sides (1, 1), influence r_a = 1 m, constant centre force
  (2, 2) N, k_p = 3.3, tau = 0.05 (paper). k_OA is not given by the paper:
  1 (docs/model.md#eq-5-obstacle-avoidance). Agents and centre start as in the alpha = 1 swarming case.
kind: navigation
duration_s: 60.0
sample_time_s: 0.01
substeps: 5
formation: {alpha_m: 1.0}
avoidance: {k_oa: 1.0, tau_per_m: 0.05, k_p: 3.3}
centre:
  position_m: [1.0, 1.0]
  law: {kind: constant, force_N: [2.0, 2.0]}
obstacles:
  - {id: 1, shape: rectangle, centre_m: [5.0, 5.8], half_extent_m: [1.0, 1.0], influence_m: 1.0}
robots:
  - {id: 1, position_m: [0.0, 2.0]}
  - {id: 2, position_m: [1.0, 2.0]}
  - {id: 3, position_m: [2.0, 0.0]}
  - {id: 4, position_m: [0.0, 1.0]}
