# docs/table2.md#departures (item 2): the buffer length L (traffic.buffer_packets) and the
# other model choices that change the fallen share by less than 0.5 points (the LOS rule, ZOH
# instead of Euler, no shadowing), and CICA fed with the controller's view of the cost.
# N = 30, 60 episodes, seed 7; CICA (0.12, 56) and fixed power.
#   cosim sweep sweeps/buffer-length.yaml
scenario: scenarios/n30.yaml
schemes: [cica, fixed]
episodes: 60
seed: 7
cells:
  buffer:
    grid: {traffic.buffer_packets: [1, 2, 4, 10]}
  los_threshold: {set: {channel.los_mode: threshold}}
  zoh: {set: {plant.discretisation: zoh}}
  no_shadowing: {set: {channel.shadowing_std_db_los: 0.0, channel.shadowing_std_db_nlos: 0.0}}
  cica_controller_cost:
    schemes: [cica]
    set: {schemes.cica.cost_source: controller}
