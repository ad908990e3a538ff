name: mobility
scenario:
- scenarios/n25.yaml
- scenarios/n30.yaml
- scenarios/n35.yaml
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
  moving_1mps:
    set:
      deployment.mobility.model: random_direction
      deployment.mobility.speed_mps: 1.0
  moving_3mps:
    set:
      deployment.mobility.model: random_direction
      deployment.mobility.speed_mps: 3.0
task_episodes: 25
