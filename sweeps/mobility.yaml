# docs/mobility.md#results: Table II when the subnetworks move (issue 17): every access point
# (with its sensor) drives in straight lines at 1 or 3 m/s, a new uniform heading at a wall,
# turning round when it comes within min_ap_distance_m of another (the authors' CADIC rule);
# positions, LOS, path loss and map shadowing updated every 10 ms; the Rayleigh fading AR(1)
# at the speed's correlation rho = J0(2 pi v fc / c T)^2 (0.9921 at 1 m/s, 0.9307 at 3 m/s at 6 GHz).
# N = 25, 30, 35, 200 episodes x 4000 steps, seed 2024.
#   cosim sweep sweeps/mobility.yaml
scenario: [scenarios/n25.yaml, scenarios/n30.yaml, scenarios/n35.yaml]
schemes: [no_interference, cica, fixed, rr5, rr10, mpr]
episodes: 200
seed: 2024
cells:
  moving_1mps: {set: {deployment.mobility.model: random_direction, deployment.mobility.speed_mps: 1.0}}
  moving_3mps: {set: {deployment.mobility.model: random_direction, deployment.mobility.speed_mps: 3.0}}
