# Table II (README "Reproducing Table II" and "The paper's full study, reproduced"): every
# scheme at N = 25, 30, 35, 500 episodes x 4000 steps, evaluation seed 2024, plus CICA with the
# (k, eta0) that `cosim tune scenarios/n30.yaml --sampler-seed 1` learned (results/tune-n30).
#   cosim sweep sweeps/table2.yaml
scenario: [scenarios/n25.yaml, scenarios/n30.yaml, scenarios/n35.yaml]
schemes: [no_interference, cica, fixed, rr5, rr10, mpr, learned_n30]
episodes: 500
seed: 2024
policies:
  learned_n30: {k: 0.60276017938016, eta0: 6.9915573462773715}
