name: fig5_reverse_tracking
description: >
  Paper Fig. 5, "v_r < 0": the robot tracks while driving backwards. In the
  paper's notation the subscript r is the robot (rho_r, phi_r, theta_r) and
  d the reference, and Eq. 13 (N) is the backing law, so the case is a
  reference driving forwards along its heading and a robot facing the
  other way: theta_e = pi, the mode rule picks reverse (Eq. 13), rho_e and
  phi_e converge with theta_e near pi and v < 0, and once the reference has
  stopped the heading mode (Eq. 14) turns the robot through pi to
  theta_e = 0. The paper gives no poses; we choose a reference from (3, 2)
  with heading pi at 0.5 m/s for 6 s (it stops at (0, 2)) and a robot at
  (4, 1) with heading 0. (A reference with v < 0 that the robot follows
  facing its direction of travel is the same motion with theta_d relabelled
  by pi; the tracker then drives forwards, docs/tracking.md section 6.)
  Polar origin (0, -8), 10 m from the stop point: there the 0.005 rad phi
  deadband is 5 cm wide tangentially, like the radial one, and wider than
  the ~2 cm the robot rolls while the heading mode stops it from 0.5 m/s
  (with the origin at (0, 0) it is 1 cm, and the robot leaves the deadband
  once and comes back).
kind: tracking
duration_s: 14.0
sample_time_s: 0.01
tracking: {origin_m: [0.0, -8.0]}
reference: {position_m: [3.0, 2.0], heading_rad: 3.141592653589793, v_mps: 0.5, omega_radps: 0.0, stop_time_s: 6.0}
robots:
  - {id: 1, position_m: [4.0, 1.0], heading_rad: 0.0}
