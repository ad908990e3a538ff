# docs/what-moves.md#noise-calibration: the no-interference p99 at N = 30 over 500 episodes
# (seed 2024) for each change from the defaults, one change at a time.
#   cosim sweep sweeps/noise-calibration.yaml
scenario: scenarios/n30.yaml
schemes: [no_interference]
episodes: 500
seed: 2024
cells:
  process_noise:                 # s = 0 is the default (the table's first row)
    grid: {plant.process_noise_std: [0.0, 0.0005, 0.001]}
  measurement_noise:
    grid: {plant.measurement_noise: [0.045, 0.04]}
  initial_state_spread:
    grid: {plant.initial_state_spread: [0.15]}
