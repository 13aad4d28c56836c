name: radio_fig4
description: >
  Integration test of the simulated radio in exchange relay
  (tests/integration/test_equivalence.sh ... relay): the four agents and the
  obstacle of scenarios/fig4_obstacle_alpha1.yaml, cut to 12 s (the team
  reaches the obstacle, so the centre copies, corrected from what each robot
  heard, differ), robot 4 leaves at 6 s (its peers forget it after the
  timeout), and a radio with range, loss and latency.
kind: navigation
duration_s: 12.0
sample_time_s: 0.01
substeps: 5
formation: {alpha_m: 1.0}
avoidance: {k_oa: 1.0, tau_per_m: 0.05, k_p: 3.3}
centre:
  position_m: [1.0, 1.0]
  law: {kind: constant, force_N: [2.0, 2.0]}
obstacles:
  - {id: 1, shape: rectangle, centre_m: [5.0, 5.8], half_extent_m: [1.0, 1.0], influence_m: 1.0}
faults:
  - {robot_id: 4, time_s: 6.0, kind: leave}
network:
  exchange: relay
  radio: {range_m: 2.8, loss_probability: 0.3, latency_samples: 2, seed: 7, peer_timeout_s: 0.2}
robots:
  - {id: 1, position_m: [0.0, 2.0]}
  - {id: 2, position_m: [1.0, 2.0]}
  - {id: 3, position_m: [2.0, 0.0]}
  - {id: 4, position_m: [0.0, 1.0]}
