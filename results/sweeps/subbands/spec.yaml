name: subbands
scenario: scenarios/subbands-n30.yaml
episodes: 20
seed: 2024
task_episodes: 10
set:
  channel.doppler_hz: 60.0
grid:
  channel.fading_model:
  - static
  - ar1
zip:
  deployment.subnetworks:
  - 20
  - 30
  - 40
  - 60
  deployment.area_m:
  - - 20
    - 20
  - - 20
    - 20
  - - 21.38
    - 21.38
  - - 26.19
    - 26.19
cells:
  single:
    set:
      radio.subbands: 1
    schemes:
    - no_interference
    - fixed
    - cica
  split:
    grid:
      radio.subbands:
      - 2
      - 3
      - 4
    schemes:
    - fixed
    - cica
    - fixed_random
    - random
    - sequential_greedy
    - sisa
    - colouring
    - least_interfered
    - sisa_cica
    - control_aware
