name: fixed_centre_alpha3
description: >
  alpha = 3 m with the paper's gains for alpha = 3 (k_sk = 100, k_r = 1000, as
  in its reference [7]; the scaling rule gives 99.9 and 999.9), centre fixed
  at (4, 5), the four agents of Section III.C. Expected (docs/model.md#properties-the-tests-check): a
  square of radius r* = 3.055 m with 90-degree gaps within about 1.5 s.
kind: navigation
duration_s: 4.0
sample_time_s: 0.01
substeps: 5
formation: {alpha_m: 3.0, k_sk: 100.0, k_r: 1000.0}
centre:
  position_m: [4.0, 5.0]
  law: {kind: none}
robots:
  - {id: 1, position_m: [5.0, 5.0]}
  - {id: 2, position_m: [2.0, 4.0]}
  - {id: 3, position_m: [4.0, 4.0]}
  - {id: 4, position_m: [5.0, 1.0]}
