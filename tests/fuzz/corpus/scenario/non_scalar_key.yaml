robots:
  - {position_m: [0, 1], {a: b}: 1}
  - {position_m: [1, 0]}
