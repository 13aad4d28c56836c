name: fig5_reverse_tracking
description: >
  Paper Fig. 5: sliding-mode tracking of a reference that drives backwards
  (v_r < 0). The paper gives no poses; we choose a reference from (3, 2)
  with heading 0 reversing at 0.5 m/s for 6 s, then stopping, and a robot
  at (4, 1) facing the direction of travel (heading pi). Expected: rho_e and
  phi_e converge first with theta_e near pi (reverse mode), then, once the
  reference has stopped, the heading mode brings theta_e to 0.
kind: tracking
duration_s: 14.0
sample_time_s: 0.01
reference: {position_m: [3.0, 2.0], heading_rad: 0.0, v_mps: -0.5, omega_radps: 0.0, stop_time_s: 6.0}
robots:
  - {id: 1, position_m: [4.0, 1.0], heading_rad: 3.141592653589793}
