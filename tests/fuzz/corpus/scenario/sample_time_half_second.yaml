sample_time_s: 0.5
robots:
  - {position_m: [0, 1]}
  - {position_m: [1, 0]}
