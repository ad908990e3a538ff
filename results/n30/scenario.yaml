name: n30
episodes: 500
horizon_steps: 4000
seed: 2024
deployment:
  subnetworks: 30
  area_m:
  - 20.0
  - 20.0
  radius_m: 2.0
  min_ap_distance_m: 2.0
  sensor_distance_m:
  - 0.5
  - 2.0
  placement_attempts: 20000
  mobility:
    model: static
    speed_mps: 0.0
    update_ms: 10
    waypoints: []
    waypoint_edges: []
channel:
  carrier_ghz: 6.0
  clutter_density: 0.6
  clutter_size_m: 2.0
  los_mode: random
  shadowing_std_db_los: 4.0
  shadowing_std_db_nlos: 7.2
  shadowing_correlation_m: 10.0
  min_distance_m: 0.5
  fading: rayleigh
  fading_model: static
  fading_coherence_ms: 0
  doppler_hz: 0.0
  fading_generator: counter
  shadowing_grid_m: 0.1
radio:
  bandwidth_hz: 3000000.0
  noise_figure_db: 10.0
  temperature_k: 290.0
  p_max_dbm: 0.0
  subbands: 1
  link_model: shannon
traffic:
  period_ms: 2
  phase: random
  packet_bytes: 128
  buffer_packets: 4
plant:
  A_c:
  - - 0.0
    - 1.0
    - 0.0
    - 0.0
  - - 0.0
    - 0.0
    - -1.78
    - 0.0
  - - 0.0
    - 0.0
    - 0.0
    - 1.0
  - - 0.0
    - 0.0
    - 106.91
    - 0.0
  B_c:
  - - 0.0
  - - 1.97
  - - 0.0
  - - -18.18
  Q:
  - - 1.0
    - 0.0
    - 0.0
    - 0.0
  - - 0.0
    - 10.0
    - 0.0
    - 0.0
  - - 0.0
    - 0.0
    - 10.0
    - 0.0
  - - 0.0
    - 0.0
    - 0.0
    - 100.0
  R:
  - - 0.1
  discretisation: euler
  gain: dlqr
  initial_state_spread: 0.2
  measurement_noise: 0.05
  process_noise_std: 0.0
  state_bound:
  - 100.0
  - 1000.0
  - 1000.0
  - 1000.0
  force_bound: 1000.0
  wrap_angle: false
  control_delay_ms: 0
metrics:
  x_threshold_m: 0.68
  theta_threshold_rad: 0.17278759594743862
  histogram_bins: 140
  histogram_range_log10:
  - -4.0
  - 3.0
  diverged_cost: 1000.0
schemes:
  no_interference:
    kind: no_interference
  fixed:
    kind: fixed
    power_mw: 1.0
  rr5:
    kind: round_robin
    subslots: 5
  rr10:
    kind: round_robin
    subslots: 10
  cica:
    kind: cica
    k: 0.12
    eta0: 56.0
    cost_source: plant
  mpr:
    kind: mpr
    p_min_dbm: -40.0
    grad_tol: 1.0e-06
    max_iter: 50
    max_backtracks: 30
    armijo: 0.0001
    damping: 1.0e-09
    solver: compiled
    cache: true
    cache_per_episode: 4096
  cica_tuned:
    kind: cica
    k: 0.40937138529380235
    eta0: 137.74708040324188
    cost_source: plant
