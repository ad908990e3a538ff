study: n30-timing
storage: sqlite:///results/tune-n30-seed3/study.db
paths: relative to the directory cosim tune ran in
scheme: cica
objectives: paper
objectives_description: 'paper Sec. III-A eq. (11): f1 = mean, f2 = max of the per-plant
  mean LQR costs'
policy: trial 119
trial: 119
k: 0.09375039666331443
eta0: 129.90458513089447
selection: 'lowest validation fallen share among the Pareto front and the paper''s
  policy; ties: lowest validation p99, then lowest validation median, then the earlier
  candidate'
validation:
  seed: 2026
  episodes: 60
  table: validation.csv
  chosen:
    policy: trial 119
    kind: front
    trial: 119
    k: 0.09375039666331443
    eta0: 129.90458513089447
    episodes: 60
    seed: 2026
    p99: 77526580.22996303
    median: 7.206987049757277
    mean: 1280952.2579849535
    fallen_share: 0.020555555555555556
    failure_rate: 0.15178541666666667
  rows:
  - policy: trial 119
    kind: front
    trial: 119
    k: 0.09375039666331443
    eta0: 129.90458513089447
    episodes: 60
    seed: 2026
    p99: 77526580.22996303
    median: 7.206987049757277
    mean: 1280952.2579849535
    fallen_share: 0.020555555555555556
    failure_rate: 0.15178541666666667
  - policy: paper (0.12, 56)
    kind: paper
    trial: null
    k: 0.12
    eta0: 56.0
    episodes: 60
    seed: 2026
    p99: 88660002.46813026
    median: 2.9333470310619485
    mean: 1464571.2884130557
    fallen_share: 0.02277777777777778
    failure_rate: 0.0603725
  - policy: fixed 1 mW
    kind: fixed
    trial: null
    k: null
    eta0: null
    episodes: 60
    seed: 2026
    p99: 105566208.94881576
    median: 2.324720952786702
    mean: 8036717.387767585
    fallen_share: 0.08
    failure_rate: 0.0786898611111111
training_choice:
  rule: lowest training p99 on the Pareto front (the paper's)
  trial: 119
  k: 0.09375039666331443
  eta0: 129.90458513089447
  p99_training: 85951690.83732402
p99_training: 85951690.83732402
f1: 1522791.4965802191
f2: 96240817.03277895
complete_trials: 200
saturation:
  objectives: paper
  saturated_trials: 200
  complete_trials: 200
  share_threshold: 0.01
  fallen_cost: 1000.0
  warning: 'objectives saturate: 200 of 200 complete trials lost more than 1% of their
    plants (mean LQR cost > diverged_cost = 1000), so their p99 is a fallen plant''s
    cost and f1, f2 (paper) are dominated by the fallen plants; the training landscape
    is flat: trust the validation table, not the training ranking'
warnings:
- 'objectives saturate: 200 of 200 complete trials lost more than 1% of their plants
  (mean LQR cost > diverged_cost = 1000), so their p99 is a fallen plant''s cost and
  f1, f2 (paper) are dominated by the fallen plants; the training landscape is flat:
  trust the validation table, not the training ranking'
- 'the chosen policy''s validation p99 (7.753e+07) is above diverged_cost = 1000:
  more than 1 % of its plants fall on the validation episodes'
training:
  scenario: scenarios/n30.yaml
  overrides: []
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
cosim_run: cosim run scenarios/n30.yaml --schemes cica --set schemes.cica.k=0.09375039666331443
  --set schemes.cica.eta0=129.90458513089447
pareto_front:
- trial: 119
  k: 0.09375039666331443
  eta0: 129.90458513089447
  f1: 1522791.4965802191
  f2: 96240817.03277895
  p99: 85951690.83732402
  fallen: 0.021666666666666667
