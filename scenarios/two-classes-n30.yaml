# The paper's N = 30 factory with two classes of subnetworks as in the authors' CADIC code
# (github abodedaniel/CADIC, System_Environments/control_env.py, WNCSEnv.reset, lines 174-200):
# each subnetwork draws the half-length of its nonlinear cart-pole's pole, 0.05 m or 0.1 m, and
# the length sets its sensor period (0.05 m: every TTI, 0.1 m: every 3 TTIs) and its LQR gain;
# packets are drawn from the code's list D = [64 x 8 bits] (docs/model.md#subnetwork-classes).
# Every number of the model lives here; cosim has no hidden constants.
name: two-classes-n30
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
  classes:                       # docs/model.md#subnetwork-classes
    - name: short_pole
      share: 0.5                 # WNCSEnv.reset: the half-length drawn uniformly from [0.05, 0.1]
      plant: {cartpole: {half_length_m: 0.05}}   # control_env.py: length 0.05
      period_ms: 1               # WNCSEnv.reset: length 0.05 -> a packet every TTI
      packet_bytes: [64]         # WNCSEnv: D = [64 x 8] bits, drawn per subnetwork
    - name: long_pole
      share: 0.5
      plant: {cartpole: {half_length_m: 0.1}}    # control_env.py: length 0.1
      period_ms: 3               # WNCSEnv.reset: length 0.1 -> a packet every 3 TTIs
      packet_bytes: [64]         # WNCSEnv: D = [64 x 8] bits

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

traffic:
  period_ms: 2                   # Table I: T_n (each class sets its own)
  phase: random                  # per-plant sampling phase in [0, T)
  packet_bytes: 128              # Table I: D_n (each class sets its own)
  buffer_packets: 4              # L_n (the paper leaves it open; docs/model.md#buffer)

plant:                           # docs/model.md#nonlinear-cartpole
  dynamics: nonlinear_cartpole   # gym's equations, Euler at the 1 ms step (CartPole.state_update, lines 81-103)
  cartpole:
    masscart_kg: 0.5             # control_env.py, CartPole: masscart
    masspole_kg: 0.1             # masspole
    half_length_m: 0.1           # length (half the pole), 0.1 or 0.05 (WNCSEnv.reset, lines 174-200)
    gravity_mps2: 9.8            # gravity
  Q: [[1, 0, 0, 0], [0, 10, 0, 0], [0, 0, 10, 0], [0, 0, 0, 100]]   # control_env.py line 159
  R: [[0.1]]
  gain: lqr                      # continuous LQR of the linearisation (length_to_optim_k, lines 150-152)
  failure: {x: 3.0, theta: 0.3490658503988659}  # check_stop_condition: |x| > 3.0 m, |theta| > 20 degrees
  initial_state_spread: 0.2      # as the paper's scenarios (x0 ~ U[-0.2, 0.2] per state)
  measurement_noise: 0.05        # U[-0.05, 0.05] per state (control_env.py)
  process_noise_std: 0.0
  state_bound: [100, .inf, .inf, .inf]  # x saturates at +-100, the velocities are free (state_update)
  force_bound: 1000              # the force saturates at +-1000 N (state_update)
  wrap_angle: true               # the code folds theta back (it resets it past 2 pi)
  control_delay_ms: 0

metrics:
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
