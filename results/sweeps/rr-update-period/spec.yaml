name: rr-update-period
scenario: scenarios/n30.yaml
schemes:
- rr1
seed: 2024
set:
  schemes.rr1.kind: round_robin
  schemes.rr1.subslots: 1
grid:
  traffic.period_ms:
  - 1
  - 2
  plant.control_delay_ms:
  - 0
  - 1
zip:
  deployment.subnetworks:
  - 3
  - 4
  - 5
  - 6
  - 7
  episodes:
  - 1000
  - 750
  - 600
  - 500
  - 428
task_episodes: 25
