# docs/table2.md#departures (item 2): halving the offered load at N = 30 (64-byte packets,
# or one packet every 4 ms) against the default load; CICA (0.12, 56) and fixed power.
# 60 episodes, seed 7.
#   cosim sweep sweeps/load-halving.yaml
scenario: scenarios/n30.yaml
schemes: [cica, fixed]
episodes: 60
seed: 7
cells:
  default: {}
  packet_64_bytes: {set: {traffic.packet_bytes: 64}}
  period_4_ms: {set: {traffic.period_ms: 4}}
