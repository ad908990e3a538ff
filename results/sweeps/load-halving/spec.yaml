name: load-halving
scenario: scenarios/n30.yaml
schemes:
- cica
- fixed
episodes: 60
seed: 7
cells:
  default: {}
  packet_64_bytes:
    set:
      traffic.packet_bytes: 64
  period_4_ms:
    set:
      traffic.period_ms: 4
task_episodes: 25
