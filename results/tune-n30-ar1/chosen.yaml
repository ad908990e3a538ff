study: n30-ar1
storage: sqlite:///results/tune-n30-ar1/study.db
paths: relative to the directory cosim tune ran in
scheme: cica
objectives: paper
objectives_description: 'paper Sec. III-A eq. (11): f1 = mean, f2 = max of the per-plant
  mean LQR costs'
policy: trial 44
trial: 44
k: 0.10255519532764121
eta0: 95.72184018774888
selection: 'lowest validation fallen share among the Pareto front and the paper''s
  policy; ties: lowest validation p99, then lowest validation median, then the earlier
  candidate'
validation:
  seed: 2026
  episodes: 60
  table: validation.csv
  chosen:
    policy: trial 44
    kind: front
    trial: 44
    k: 0.10255519532764121
    eta0: 95.72184018774888
    episodes: 60
    seed: 2026
    p99: 10.501946461285032
    median: 2.9902013489858588
    mean: 7.039280318352933
    fallen_share: 0.0005555555555555556
    failure_rate: 0.00278625
  rows:
  - policy: trial 44
    kind: front
    trial: 44
    k: 0.10255519532764121
    eta0: 95.72184018774888
    episodes: 60
    seed: 2026
    p99: 10.501946461285032
    median: 2.9902013489858588
    mean: 7.039280318352933
    fallen_share: 0.0005555555555555556
    failure_rate: 0.00278625
  - policy: paper (0.12, 56)
    kind: paper
    trial: null
    k: 0.12
    eta0: 56.0
    episodes: 60
    seed: 2026
    p99: 9.184870636816395
    median: 2.766473602569835
    mean: 49.90977642273965
    fallen_share: 0.0011111111111111111
    failure_rate: 0.002859861111111111
  - policy: fixed 1 mW
    kind: fixed
    trial: null
    k: null
    eta0: null
    episodes: 60
    seed: 2026
    p99: 38098.950713447135
    median: 2.9167665965698406
    mean: 54921.99645489029
    fallen_share: 0.03277777777777778
    failure_rate: 0.02024902777777778
training_choice:
  rule: lowest training p99 on the Pareto front (the paper's)
  trial: 44
  k: 0.10255519532764121
  eta0: 95.72184018774888
  p99_training: 15.304973482773056
p99_training: 15.304973482773056
f1: 3.9425262328879285
f2: 67.93583719562582
complete_trials: 200
saturation:
  objectives: paper
  saturated_trials: 10
  complete_trials: 200
  share_threshold: 0.01
  fallen_cost: 1000.0
  warning: null
warnings: []
training:
  scenario: scenarios/n30.yaml
  overrides:
  - channel.fading_model=ar1
  - channel.doppler_hz=60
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
cosim_run: cosim run scenarios/n30.yaml --set channel.fading_model=ar1 --set channel.doppler_hz=60
  --schemes cica --set schemes.cica.k=0.10255519532764121 --set schemes.cica.eta0=95.72184018774888
pareto_front:
- trial: 44
  k: 0.10255519532764121
  eta0: 95.72184018774888
  f1: 3.9425262328879285
  f2: 67.93583719562582
  p99: 15.304973482773056
  fallen: 0.0
