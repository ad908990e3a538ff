name: noise-calibration
scenario: scenarios/n30.yaml
schemes:
- no_interference
episodes: 500
seed: 2024
cells:
  process_noise:
    grid:
      plant.process_noise_std:
      - 0.0
      - 0.0005
      - 0.001
  measurement_noise:
    grid:
      plant.measurement_noise:
      - 0.045
      - 0.04
  initial_state_spread:
    grid:
      plant.initial_state_spread:
      - 0.15
task_episodes: 25
