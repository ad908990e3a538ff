study: n30-d0
storage: sqlite:///results/tune-n30/study.db
paths: relative to the directory cosim tune ran in
scheme: cica
objectives: paper
objectives_description: 'paper Sec. III-A eq. (11): f1 = mean, f2 = max of the per-plant
  mean LQR costs'
policy: paper (0.12, 56)
trial: null
k: 0.12
eta0: 56.0
selection: 'lowest validation fallen share among the Pareto front and the paper''s
  policy; ties: lowest validation p99, then lowest validation median, then the earlier
  candidate'
validation:
  seed: 2026
  episodes: 60
  table: validation.csv
  chosen:
    policy: paper (0.12, 56)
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
  rows:
  - policy: trial 98
    kind: front
    trial: 98
    k: 0.31555242916602055
    eta0: 141.75634057313178
    episodes: 60
    seed: 2026
    p99: 93520759.33099791
    median: 70.55506706835155
    mean: 1700564.485003572
    fallen_share: 0.025555555555555557
    failure_rate: 0.5984504166666667
  - policy: trial 34
    kind: front
    trial: 34
    k: 0.40937138529380235
    eta0: 137.74708040324188
    episodes: 60
    seed: 2026
    p99: 93165835.31408142
    median: 70.59967366289203
    mean: 1767286.304520622
    fallen_share: 0.025
    failure_rate: 0.58977
  - policy: trial 143
    kind: front
    trial: 143
    k: 0.09092810896886377
    eta0: 138.36491330037094
    episodes: 60
    seed: 2026
    p99: 77067769.96196227
    median: 9.972488739752436
    mean: 1466158.932878889
    fallen_share: 0.023333333333333334
    failure_rate: 0.17217444444444444
  - policy: trial 184
    kind: front
    trial: 184
    k: 0.3554669926267083
    eta0: 8.762599793534093
    episodes: 60
    seed: 2026
    p99: 97292055.69942625
    median: 2.4346536637668263
    mean: 2741016.666908088
    fallen_share: 0.052222222222222225
    failure_rate: 0.044985694444444446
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
  trial: 34
  k: 0.40937138529380235
  eta0: 137.74708040324188
  p99_training: 85698787.1949726
p99_training: null
f1: null
f2: null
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
- 'the chosen policy''s validation p99 (8.866e+07) is above diverged_cost = 1000:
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
cosim_run: cosim run scenarios/n30.yaml --schemes cica --set schemes.cica.k=0.12 --set
  schemes.cica.eta0=56.0
pareto_front:
- trial: 98
  k: 0.31555242916602055
  eta0: 141.75634057313178
  f1: 1600573.6194365546
  f2: 103069866.45108165
  p99: 86607229.54260536
  fallen: null
- trial: 34
  k: 0.40937138529380235
  eta0: 137.74708040324188
  f1: 1659509.0579955967
  f2: 101809574.97789776
  p99: 85698787.1949726
  fallen: null
- trial: 143
  k: 0.09092810896886377
  eta0: 138.36491330037094
  f1: 1672180.5278294648
  f2: 100603281.6270535
  p99: 94818135.66322139
  fallen: null
- trial: 184
  k: 0.3554669926267083
  eta0: 8.762599793534093
  f1: 2976350.258798598
  f2: 100077678.95238623
  p99: 95669918.853022
  fallen: null
