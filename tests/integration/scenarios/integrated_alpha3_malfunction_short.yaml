name: integrated_alpha3_malfunction_short
description: >
  Integration test copy of scenarios/integrated_alpha3_malfunction.yaml
  (tests/integration/test_equivalence.sh, exchange relay), shortened to
  24 s: the 20 s hold of the heading controllers and the first batches of
  waypoints, with robot 4's scheduled malfunction moved from 50 s to 22 s
  so that it falls inside the run, while the others track waypoints.
  Everything else as in the original; keep the two in sync.
kind: integrated
duration_s: 24.0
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
  - {robot_id: 4, time_s: 22.0, kind: leave}
schedule: {hold_s: 20.0, batch_s: 3.0, generation_s: 1.0, waypoint_period_s: 0.1}
