# docs/short-packets.md: Table II at N = 30 with the Shannon drain and with the
# finite-blocklength link (radio.link_model, issue 17): every packet received with
# probability 1 - epsilon of the Polyanskiy-Poor-Verdu normal approximation. The paper's
# protocol, 500 episodes x 4000 steps, evaluation seed 2024, static channel.
#   cosim sweep sweeps/fbl.yaml --out results/sweeps/fbl
name: fbl
scenario: scenarios/n30.yaml
schemes: [no_interference, fixed, rr5, rr10, cica, mpr]
episodes: 500
seed: 2024
grid:
  radio.link_model: [shannon, finite_blocklength]
