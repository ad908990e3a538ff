# docs/table2.md#departures (item 3), docs/what-moves.md#rr-update-period: N = P subnetworks, round robin with one sub-slot per
# TTI (a turn every P ms), 3000 plants per cell (episodes = 3000 / P), a fresh sample at each
# turn (traffic.period_ms = 1) or a sample every 2 ms (the paper's traffic), with the paper's
# loop (plant.control_delay_ms = 0) and with one more ms of delay (1). Seed 2024.
#   cosim sweep sweeps/rr-update-period.yaml
scenario: scenarios/n30.yaml
schemes: [rr1]
seed: 2024
set:
  schemes.rr1.kind: round_robin
  schemes.rr1.subslots: 1
zip:                             # P and the episodes that make 3000 plants
  deployment.subnetworks: [3, 4, 5, 6, 7]
  episodes: [1000, 750, 600, 500, 428]   # $((3000 / P)), as the docs' command
grid:
  traffic.period_ms: [1, 2]
  plant.control_delay_ms: [0, 1]
