# The paper's N = 30 factory with robots on aisles (docs/mobility.md): a 3 x 3 grid of aisle
# crossings 6 m apart, each robot at 1.5 m/s to a uniformly chosen neighbouring crossing.
# Every number of the model lives here; cosim has no hidden constants.
name: aisles-n30
episodes: 500            # Sec. IV-C: 500 evaluation episodes
horizon_steps: 4000      # J = 4000 steps of 1 ms
seed: 2024               # evaluation seed (tuning uses its own, see `cosim tune`)

deployment:
  subnetworks: 30
  area_m: [20, 20]               # Table I: factory area
  radius_m: 2                    # Table I: subnetwork radius
  min_ap_distance_m: 2           # docs/model.md#deployment: APs at least r apart
  sensor_distance_m: [0.5, 2.0]  # docs/model.md#deployment: sensor 0.5-2 m from its AP
  placement_attempts: 20000      # rejection-sampling budget before a density is refused
  mobility:                      # docs/mobility.md: static (the paper), random_direction, waypoints
    model: waypoints
    speed_mps: 1.5
    update_ms: 10
    waypoints: [[4, 4], [10, 4], [16, 4], [4, 10], [10, 10], [16, 10], [4, 16], [10, 16], [16, 16]]
    waypoint_edges: [[0, 1], [1, 2], [3, 4], [4, 5], [6, 7], [7, 8],
                     [0, 3], [3, 6], [1, 4], [4, 7], [2, 5], [5, 8]]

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
  fading_generator: counter      # block/ar1 draws in the kernels: the ziggurat (or box_muller; stream: numpy)
  shadowing_grid_m: 0.1          # moving subnetworks: the shadowing map's grid (the authors' 0.1 m)

radio:
  bandwidth_hz: 3.0e+6           # Table I
  noise_figure_db: 10            # Table I
  temperature_k: 290
  p_max_dbm: 0                   # Table I: Pmax
  subbands: 1                    # K = 1: the paper's one shared band (docs/subbands.md)
  interference: {medium: dense, cutoff_db: -30, neighbours: 128}  # dense: every link summed (docs/model.md#sparse-interference)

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

schemes:                         # Sec. IV-B: the benchmarks, and CICA
  no_interference: {}
  fixed: {power_mw: 1.0}
  rr5: {kind: round_robin, subslots: 5}
  rr10: {kind: round_robin, subslots: 10}
  cica: {k: 0.12, eta0: 56, cost_source: plant}   # trained k*, eta0* (Sec. IV-A3)
  mpr: {p_min_dbm: -40}                          # Max Prod Rate (Sec. IV-B); solver: docs/mpr.md
