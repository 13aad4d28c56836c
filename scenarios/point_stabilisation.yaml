name: point_stabilisation
description: >
  Paper Section IV.B, point stabilisation: a stationary reference at (2, 2)
  with heading pi/2; the robot starts at (4, 1) facing +x. Expected: the
  position errors enter their deadbands, then the heading mode aligns it.
kind: tracking
duration_s: 12.0
sample_time_s: 0.01
reference: {position_m: [2.0, 2.0], heading_rad: 1.5707963267948966, v_mps: 0.0}
robots:
  - {id: 1, position_m: [4.0, 1.0], heading_rad: 0.0}
