kind: navigation
duration_s: 0.3
avoidance: {k_oa: 2.0, tau_per_m: 0.1, k_p: 1.0, min_distance_m: 0.05, entry_force: formation}
agent: {mass_kg: 2.0, damping_Nspm: 0.5, extra_damping_Nspm: 4.0, charge_C: 1.5, max_speed_mps: 3.0}
centre:
  law: {kind: sinusoidal, amplitude_N: 3.0, length_m: 4.0, force_N: [1.0, 0.0]}
robots:
  - {id: 1, position_m: [0.0, 1.0]}
  - {id: 2, position_m: [1.0, 0.0]}
  - {id: 3, position_m: [-1.0, 0.0]}
  - {id: 4, position_m: [0.0, -1.0]}
