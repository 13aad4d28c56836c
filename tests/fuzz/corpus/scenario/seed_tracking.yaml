kind: tracking
duration_s: 0.2
sample_time_s: 0.01
reference: {position_m: [1.0, 0.0], heading_rad: 1.0, v_mps: -0.4, omega_radps: 0.2, stop_time_s: 0.1}
robot: {substeps: 4}
disturbance: {}
tracking: {}
robots:
  - {id: 1, position_m: [0.5, -0.5], heading_rad: 0.5}
