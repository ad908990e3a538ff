study: n30-coh10
storage: sqlite:///runs/tune-n30-coh10/study.db
scheme: cica
trial: 52
k: 0.18198771635273997
eta0: 30.975549097754822
p99_training: 70.3504434680524
f1_mean: 7663.700527576778
f2_max: 2683089.527343709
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
cosim_run: cosim run scenarios/n30.yaml --set channel.fading_coherence_ms=10 --schemes
  cica --set schemes.cica.k=0.18198771635273997 --set schemes.cica.eta0=30.975549097754822
pareto_front:
- trial: 52
  k: 0.18198771635273997
  eta0: 30.975549097754822
  f1_mean: 7663.700527576778
  f2_max: 2683089.527343709
  p99: 70.3504434680524
