name: buffer-length
scenario: scenarios/n30.yaml
schemes:
- cica
- fixed
episodes: 60
seed: 7
cells:
  buffer:
    grid:
      traffic.buffer_packets:
      - 1
      - 2
      - 4
      - 10
  los_threshold:
    set:
      channel.los_mode: threshold
  zoh:
    set:
      plant.discretisation: zoh
  no_shadowing:
    set:
      channel.shadowing_std_db_los: 0.0
      channel.shadowing_std_db_nlos: 0.0
  cica_controller_cost:
    schemes:
    - cica
    set:
      schemes.cica.cost_source: controller
task_episodes: 25
