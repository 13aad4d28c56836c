name: forward_tracking
description: >
  Paper Section IV.B, v_r > 0: a reference on a circle (0.5 m/s, 0.1 rad/s)
  from (3, 0) heading pi/2; the robot starts 0.7 m away, at (2.5, -0.5),
  facing the reference's start point (heading pi/4, theta_e = -pi/4). The
  paper gives no pose. The heading 0 used before put theta_e exactly at
  -pi/2, on the boundary cos(theta_e) = 0 of the forward/reverse rule: the
  first rounding decided the mode and the robot tracked in reverse.
kind: tracking
duration_s: 15.0
sample_time_s: 0.01
reference: {position_m: [3.0, 0.0], heading_rad: 1.5707963267948966, v_mps: 0.5, omega_radps: 0.1}
robots:
  - {id: 1, position_m: [2.5, -0.5], heading_rad: 0.7853981633974483}
