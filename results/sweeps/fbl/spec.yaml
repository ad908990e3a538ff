name: fbl
scenario: scenarios/n30.yaml
schemes:
- no_interference
- fixed
- rr5
- rr10
- cica
- mpr
episodes: 500
seed: 2024
grid:
  radio.link_model:
  - shannon
  - finite_blocklength
task_episodes: 25
