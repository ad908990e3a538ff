name: what-moves-table2
scenario: scenarios/n30.yaml
schemes:
- no_interference
- cica
- fixed
- rr5
- rr10
- mpr
episodes: 200
seed: 2024
cells:
  paper: {}
  delay_1ms:
    set:
      plant.control_delay_ms: 1
  packet_64_bytes:
    set:
      traffic.packet_bytes: 64
  buffer_1_packet:
    set:
      traffic.buffer_packets: 1
  ar1_60hz:
    set:
      channel.fading_model: ar1
      channel.doppler_hz: 60.0
  ar1_100hz:
    set:
      channel.fading_model: ar1
      channel.doppler_hz: 100.0
  block_10ms:
    set:
      channel.fading_model: block
      channel.fading_coherence_ms: 10
  authors_clipping:
    set:
      plant.state_bound:
      - 100
      - .inf
      - .inf
      - .inf
      plant.wrap_angle: true
  los_threshold:
    set:
      channel.los_mode: threshold
  continuous_gain:
    set:
      plant.gain: lqr
  authors_all:
    scenario: scenarios/authors-n30.yaml
task_episodes: 25
