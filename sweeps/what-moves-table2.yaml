# docs/what-moves.md: from the paper's configuration (scenarios/n30.yaml: the loop
# with no extra delay, static fading, 128-byte packets, a 4-packet FIFO, the paper's clipping,
# 3GPP LOS draw, the dlqr gain), one choice at a time, every scheme at N = 30.
# 200 episodes x 4000 steps, seed 2024.
#   cosim sweep sweeps/what-moves-table2.yaml
scenario: scenarios/n30.yaml
schemes: [no_interference, cica, fixed, rr5, rr10, mpr]
set: {channel.fading_generator: stream}   # the numpy fading draws these results were made with
episodes: 200
seed: 2024
cells:
  paper: {}
  delay_1ms: {set: {plant.control_delay_ms: 1}}
  packet_64_bytes: {set: {traffic.packet_bytes: 64}}
  buffer_1_packet: {set: {traffic.buffer_packets: 1}}
  ar1_60hz: {set: {channel.fading_model: ar1, channel.doppler_hz: 60.0}}     # 3 m/s at 6 GHz
  ar1_100hz: {set: {channel.fading_model: ar1, channel.doppler_hz: 100.0}}   # the authors' 3 m/s at 10 GHz
  block_10ms: {set: {channel.fading_model: block, channel.fading_coherence_ms: 10}}
  authors_clipping: {set: {plant.state_bound: [100, .inf, .inf, .inf], plant.wrap_angle: true}}
  los_threshold: {set: {channel.los_mode: threshold}}
  continuous_gain: {set: {plant.gain: lqr}}
  authors_all: {scenario: scenarios/authors-n30.yaml}
