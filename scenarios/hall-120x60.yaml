# A 3GPP TR 38.901 indoor-factory hall of 120 x 60 m (10 m ceiling): the hall of the InF
# large-scale calibration, TR 38.901 Table 7.8-7, for InF-SL and InF-DH (its clutter there: 20 %,
# 10 m, h_c 2 m for SL; 60 %, 2 m, h_c 6 m for DH), as the NVlabs/sionna TR 38.901 code gives it
# (src/sionna/phy/channel/tr38901/inf_scenario.py, v19.2); not checked against the TR's own table.
# Table 7.2-4 defines the InF sub-scenarios (SL/DL/SH/DH); its ranges were not verified either.
# The clutter below is the paper's (Table I), InF-DL's. At the paper's density: 30 subnetworks in
# 20 x 20 m (Table I), so 120 x 60 x 30 / 400 = 540 subnetworks; the rest is the paper's
# model (scenarios/n30.yaml). The sparse medium keeps each receiver's 128 strongest
# interferers (docs/model.md#sparse-interference).
# Every number of the model lives here; cosim has no hidden constants.
name: hall-120x60
episodes: 50               # fewer than the paper's 500: each episode holds 540 plants
horizon_steps: 4000      # J = 4000 steps of 1 ms
seed: 2024               # evaluation seed (tuning uses its own, see `cosim tune`)

deployment:
  subnetworks: 540              # 120 x 60 m x 30 / (20 x 20 m): the paper's density
  area_m: [120, 60]              # TR 38.901 Table 7.8-7: InF calibration hall
  radius_m: 2                    # Table I: subnetwork radius
  min_ap_distance_m: 2           # docs/model.md#deployment: APs at least r apart
  sensor_distance_m: [0.5, 2.0]  # docs/model.md#deployment: sensor 0.5-2 m from its AP
  placement_attempts: 360000      # the paper scenario's budget per subnetwork x 540 / 30
  mobility:                      # docs/mobility.md: static (the paper), random_direction, waypoints
    {model: static, speed_mps: 0, update_ms: 10, waypoints: [], waypoint_edges: []}

channel:
  carrier_ghz: 6                 # Table I
  clutter_density: 0.6           # Table I: InF-DL clutter density r
  clutter_size_m: 2              # Table I: clutter size
  los_mode: random               # 3GPP Bernoulli draw per link (authors' code: threshold)
  shadowing_std_db_los: 4.0      # Table I
  shadowing_std_db_nlos: 7.2     # Table I
  shadowing_correlation_m: 10    # Table I: correlation distance
  min_distance_m: 0.5            # links shorter than this use this distance in the path loss
  fading: rayleigh               # h ~ CN(0, 1) (Sec. IV-A1)
  fading_model: static           # Sec. IV-A1 "the channel is static" (or block, ar1)
  fading_coherence_ms: 0         # block only: h redrawn every k TTIs
  doppler_hz: 0                  # ar1 only: rho = J0(2 pi f_d T), f_d = v fc / c
  fading_generator: box_muller   # block/ar1 draws in the kernels: Box-Muller (or counter: the ziggurat; stream: numpy)
  shadowing_grid_m: 0.1          # the shadowing map's grid beyond 500 subnetworks on the sparse medium (the authors' 0.1 m)

radio:
  bandwidth_hz: 3.0e+6           # Table I
  noise_figure_db: 10            # Table I
  temperature_k: 290
  p_max_dbm: 0                   # Table I: Pmax
  subbands: 1                    # K = 1: the paper's one shared band (docs/subbands.md)
  link_model: shannon            # or finite_blocklength: short-packet errors (docs/short-packets.md)
  interference: {medium: sparse, cutoff_db: -30, neighbours: 128}  # docs/model.md#sparse-interference

traffic:
  period_ms: 2                   # Table I: T_n
  phase: random                  # per-plant sampling phase in [0, T)
  packet_bytes: 128              # Table I: D_n
  buffer_packets: 4              # L_n (the paper leaves it open; docs/model.md#buffer)

plant:                           # Sec. IV-A2, eq. (13); docs/model.md#plant
  A_c: [[0, 1, 0, 0], [0, 0, -1.78, 0], [0, 0, 0, 1], [0, 0, 106.91, 0]]
  B_c: [[0], [1.97], [0], [-18.18]]
  Q: [[1, 0, 0, 0], [0, 10, 0, 0], [0, 0, 10, 0], [0, 0, 0, 100]]
  R: [[0.1]]
  discretisation: euler          # A = I + A_c Ts, B = B_c Ts (or zoh)
  gain: dlqr                     # K from dlqr on the 1 ms model (or lqr: continuous)
  initial_state_spread: 0.2      # x0 ~ U[-0.2, 0.2] per component (authors' code)
  measurement_noise: 0.05        # x~ = x + U[-0.05, 0.05] per component (authors' code)
  process_noise_std: 0.0         # w ~ N(0, s^2 I); calibrated to 0, docs/what-moves.md#noise-calibration
  state_bound: [100, 1000, 1000, 1000]  # divergence saturation of x, x', theta, theta'
  force_bound: 1000              # actuator saturation (authors' code)
  wrap_angle: false              # the authors' code wraps theta into [-pi, pi)
  control_delay_ms: 0            # eq. (2): a state delivered in TTI t sets u over [t, t+1)

metrics:
  x_threshold_m: 0.68                       # Sec. IV-C failure thresholds
  theta_threshold_rad: 0.17278759594743862  # 0.055 pi
  histogram_bins: 140                       # CCDF histograms of |x| and |theta|
  histogram_range_log10: [-4, 3]
  fallen_cost: 1000                         # a plant whose mean LQR cost exceeds this has fallen

schemes:                         # Sec. IV-B: the benchmarks that run on the sparse medium, and CICA
  no_interference: {}
  fixed: {power_mw: 1.0}
  cica: {k: 0.12, eta0: 56, cost_source: plant}   # trained k*, eta0* (Sec. IV-A3)
