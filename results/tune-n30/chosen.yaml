study: n30
storage: sqlite:///runs/tune-n30/study.db
scheme: cica
trial: 194
k: 0.60276017938016
eta0: 6.9915573462773715
p99_training: 94819403.79274388
f1_mean: 2933323.211221306
f2_max: 99364352.94557804
complete_trials: 200
selection: lowest p99 on the Pareto front of (f1 mean, f2 max)
training:
  scenario: scenarios/n30.yaml
  subnetworks: 30
  horizon_steps: 4000
  episodes: 20
  seed: 2025
  k_range:
  - 0.0
  - 1.0
  eta0_range:
  - 0.0
  - 200.0
  startup_trials: 10
  ei_candidates: 24
paper:
  k: 0.12
  eta0: 56
cosim_run: cosim run scenarios/n30.yaml --schemes cica --set schemes.cica.k=0.60276017938016
  --set schemes.cica.eta0=6.9915573462773715
pareto_front:
- trial: 132
  k: 0.5043531479825194
  eta0: 12.117501442899512
  f1_mean: 2142864.2434644424
  f2_max: 102112226.54286325
  p99: 97583649.9253254
- trial: 92
  k: 0.6240490104012532
  eta0: 10.107978852111504
  f1_mean: 2569797.0040577967
  f2_max: 101570854.9441002
  p99: 97195805.56816727
- trial: 194
  k: 0.60276017938016
  eta0: 6.9915573462773715
  f1_mean: 2933323.211221306
  f2_max: 99364352.94557804
  p99: 94819403.79274388
