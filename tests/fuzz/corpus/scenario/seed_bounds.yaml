duration_s: 1e5
sample_time_s: 1e-3
robots:
  - {id: 1023999, position_m: [0, 1]}
  - {id: 0, position_m: [1e6, -1e6], heading_rad: -10}
