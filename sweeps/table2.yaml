# Table II (docs/table2.md): every scheme at N = 25, 30, 35, 500 episodes x 4000
# steps, evaluation seed 2024 (the paper's loop with no extra delay, static fading), plus CICA
# with the (k, eta0) that the re-run of the paper's study picks by the paper's rule (lowest
# training p99 on the Pareto front; results/tune-n30, trial 34). Its validation picks the
# paper's own (0.12, 56), which is the `cica` row. The same numbers as
#   cosim run scenarios/nNN.yaml --set schemes.cica_tuned.kind=cica
#     --set schemes.cica_tuned.k=0.40937138529380235 --set schemes.cica_tuned.eta0=137.74708040324188
# (results/n25, results/n30, results/n35).
#   cosim sweep sweeps/table2.yaml
scenario: [scenarios/n25.yaml, scenarios/n30.yaml, scenarios/n35.yaml]
schemes: [no_interference, cica, fixed, rr5, rr10, mpr, cica_tuned]
episodes: 500
seed: 2024
policies:
  cica_tuned: {k: 0.40937138529380235, eta0: 137.74708040324188}
