name: kill_robot_n5
description: >
  Integration test (tests/integration/test_kill_robot.sh): five agents,
  alpha = 1 m, fixed centre at the origin, 120 s. Long enough that a robot
  killed or frozen in the first 20 s leaves the other four the time to
  re-form a square of the predicted radius (the 4-robot team of Fig. 2
  converges within about 1.3 s), and that the lockstep run (~40x real
  time here) is still going when a test acts on it after the loss
  (e.g. continues a frozen robot once the world has dropped it).
kind: navigation
duration_s: 120.0
sample_time_s: 0.01
substeps: 5
formation:
  alpha_m: 1.0
centre:
  position_m: [0.0, 0.0]
  law: {kind: none}
robots:
  - {id: 1, position_m: [0.0, 2.0]}
  - {id: 2, position_m: [1.0, 2.0]}
  - {id: 3, position_m: [2.0, 0.0]}
  - {id: 4, position_m: [0.0, 1.0]}
  - {id: 5, position_m: [-1.5, -1.0]}
