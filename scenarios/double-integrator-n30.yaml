# A double integrator (2 states, 1 input) in the paper's N = 30 factory (docs/model.md).
# Every number of the model lives here; cosim has no hidden constants.
name: double-integrator-n30
episodes: 100            # a short evaluation (the paper runs 500)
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
  fading_generator: counter      # block/ar1 draws in the kernels: the ziggurat (or box_muller; stream: numpy)
  shadowing_grid_m: 0.1          # moving subnetworks: the shadowing map's grid (the authors' 0.1 m)

radio:
  bandwidth_hz: 3.0e+6           # Table I
  noise_figure_db: 10            # Table I
  temperature_k: 290
  p_max_dbm: 0                   # Table I: Pmax
  subbands: 1                    # K = 1: the paper's one shared band (docs/subbands.md)
  link_model: shannon            # or finite_blocklength: short-packet errors (docs/short-packets.md)
  downlink: ideal                # the command reaches the actuator at once (or over_the_air: docs/model.md#downlink)
  downlink_packet_bytes: 32      # over_the_air only: the command (CADIC control_env.py: 32 x 8 bits)
  downlink_share: 0.1            # over_the_air only: the downlink's share of the TTI (CADIC: 0.1 ms)
  downlink_power_dbm: 0          # over_the_air only: the access point's power
  downlink_power: fixed         # over_the_air only: at downlink_power_dbm (or uplink: the sensor's power, docs/model.md#downlink)
  interference: {medium: dense, cutoff_db: -30, neighbours: 128}  # dense: every link summed (docs/model.md#sparse-interference)

traffic:
  period_ms: 2                   # Table I: T_n
  phase: random                  # per-plant sampling phase in [0, T)
  packet_bytes: 128              # Table I: D_n
  buffer_packets: 4              # L_n (the paper leaves it open; docs/model.md#buffer)

plant:                           # docs/model.md#any-linear-plant
  # a unit mass pushed by a force: position (m) and velocity (m/s), dx/dt = v, dv/dt = u
  A_c: [[0, 1], [0, 0]]
  B_c: [[0], [1]]
  states: [position, velocity]
  Q: [[1, 0], [0, 0.1]]          # the LQR weights of position and velocity
  R: [[0.01]]
  discretisation: zoh            # exact zero-order hold of the 1 ms step
  gain: dlqr                     # K from dlqr on the 1 ms model
  failure: {position: 0.5}       # a plant fails while |position| > 0.5 m
  initial_state_spread: [0.2, 0.1]   # x0 ~ U[-s, s] per state
  measurement_noise: [0.01, 0.05]    # the sensor's error per state, U[-a, a]
  process_noise_std: [0, 0.01]       # a force disturbance on the velocity only
  state_bound: [100, 1000]       # divergence saturation per state
  force_bound: 50                # actuator saturation (N)
  wrap_angle: false
  control_delay_ms: 0

metrics:
  histogram_bins: 140                       # CCDF histograms of |state| of each failure test
  histogram_range_log10: [-4, 3]
  fallen_cost: 1000                         # a plant whose mean LQR cost exceeds this has fallen

schemes:                         # the benchmarks (the cart-pole's CICA parameters, not re-tuned
  no_interference: {}            # for this plant: `cosim tune` learns its own)
  fixed: {power_mw: 1.0}
  rr5: {kind: round_robin, subslots: 5}
  cica: {k: 0.12, eta0: 56, cost_source: plant}
