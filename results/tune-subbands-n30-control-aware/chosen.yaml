study: subbands-n30-control-aware
storage: sqlite:///results/tune-subbands-n30-control-aware/study.db
paths: relative to the directory cosim tune ran in
scheme: control_aware
kind: control_aware
objectives: paper
objectives_description: 'paper Sec. III-A eq. (11): f1 = mean, f2 = max of the per-plant
  mean LQR costs'
policy: trial 477
trial: 477
k: 0.9980544507228994
eta0: 4.5955051202911115
s2: 13.778632083700197
s3: 53.86375657638109
selection: 'lowest validation fallen share among the Pareto front and the paper''s
  policy; ties: lowest validation p99, then lowest validation median, then the earlier
  candidate'
validation:
  seed: 2026
  episodes: 60
  table: validation.csv
  chosen:
    policy: trial 477
    kind: front
    trial: 477
    k: 0.9980544507228994
    eta0: 4.5955051202911115
    s2: 13.778632083700197
    s3: 53.86375657638109
    episodes: 60
    seed: 2026
    p99: 5.014048387802728
    median: 2.258677563955122
    mean: 108.24499505076297
    fallen_share: 0.0005555555555555556
    failure_rate: 0.0021918055555555553
  rows:
  - policy: trial 488
    kind: front
    trial: 488
    k: 0.9450046336164587
    eta0: 3.2345692823283057
    s2: 12.905967720015722
    s3: 58.24957515228912
    episodes: 60
    seed: 2026
    p99: 5.15207438941092
    median: 2.246243302208235
    mean: 1387.5911288739987
    fallen_share: 0.0011111111111111111
    failure_rate: 0.0025731944444444444
  - policy: trial 427
    kind: front
    trial: 427
    k: 0.9216091146745895
    eta0: 3.7055478953001826
    s2: 12.090843272548975
    s3: 56.753206903482514
    episodes: 60
    seed: 2026
    p99: 5.21754811805982
    median: 2.2481523476527974
    mean: 716.3511594478864
    fallen_share: 0.0011111111111111111
    failure_rate: 0.0024516666666666667
  - policy: trial 486
    kind: front
    trial: 486
    k: 0.9481939110526046
    eta0: 3.916240607776719
    s2: 13.197433295066402
    s3: 57.68510959567885
    episodes: 60
    seed: 2026
    p99: 5.041577625062294
    median: 2.248780754138801
    mean: 128.6931058183281
    fallen_share: 0.0011111111111111111
    failure_rate: 0.0024895833333333332
  - policy: trial 492
    kind: front
    trial: 492
    k: 0.9594204656832231
    eta0: 3.6915555236611812
    s2: 12.984795444386714
    s3: 58.159685725393516
    episodes: 60
    seed: 2026
    p99: 5.039711957011504
    median: 2.2453523571441525
    mean: 109.5785245689237
    fallen_share: 0.0011111111111111111
    failure_rate: 0.0018058333333333333
  - policy: trial 477
    kind: front
    trial: 477
    k: 0.9980544507228994
    eta0: 4.5955051202911115
    s2: 13.778632083700197
    s3: 53.86375657638109
    episodes: 60
    seed: 2026
    p99: 5.014048387802728
    median: 2.258677563955122
    mean: 108.24499505076297
    fallen_share: 0.0005555555555555556
    failure_rate: 0.0021918055555555553
  - policy: trial 460
    kind: front
    trial: 460
    k: 0.9615108386732607
    eta0: 4.924038498069604
    s2: 13.253349170771447
    s3: 53.98836024255591
    episodes: 60
    seed: 2026
    p99: 4.984526095965795
    median: 2.273312107223438
    mean: 124.00302207813753
    fallen_share: 0.0011111111111111111
    failure_rate: 0.0027009722222222222
  - policy: trial 341
    kind: front
    trial: 341
    k: 0.8767692490636408
    eta0: 4.841891581773087
    s2: 16.479405483335213
    s3: 54.2405322270338
    episodes: 60
    seed: 2026
    p99: 5.164539794714153
    median: 2.2646295981122946
    mean: 603.2429691532564
    fallen_share: 0.0011111111111111111
    failure_rate: 0.002202222222222222
  - policy: trial 471
    kind: front
    trial: 471
    k: 0.9592068616500485
    eta0: 5.1221896535548
    s2: 12.850756321591136
    s3: 55.246238782561804
    episodes: 60
    seed: 2026
    p99: 5.031405859250057
    median: 2.277781639941247
    mean: 55.34336688404517
    fallen_share: 0.0005555555555555556
    failure_rate: 0.001757361111111111
  - policy: fixed 1 mW
    kind: fixed
    trial: null
    k: null
    eta0: null
    s2: null
    s3: null
    episodes: 60
    seed: 2026
    p99: 4.923143475680596
    median: 2.2063114785220312
    mean: 454377.5470140126
    fallen_share: 0.0044444444444444444
    failure_rate: 0.005330694444444444
training_choice:
  rule: lowest training p99 on the Pareto front (the paper's)
  trial: 460
  k: 0.9615108386732607
  eta0: 4.924038498069604
  s2: 13.253349170771447
  s3: 53.98836024255591
  p99_training: 4.930896205262097
p99_training: 5.03651254673826
f1: 2.567974212341353
f2: 5.460660284083965
complete_trials: 500
saturation:
  objectives: paper
  saturated_trials: 0
  complete_trials: 500
  share_threshold: 0.01
  fallen_cost: 1000.0
  warning: null
warnings: []
training:
  scenario: scenarios/subbands-n30.yaml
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
  - 50.0
  s2_range:
  - 0.0
  - 100.0
  s3_range:
  - 0.0
  - 150.0
  startup_trials: 100
  ei_candidates: 24
paper: null
cosim_run: cosim run scenarios/subbands-n30.yaml --schemes control_aware --set schemes.control_aware.k=0.9980544507228994
  --set schemes.control_aware.eta0=4.5955051202911115 --set schemes.control_aware.s2=13.778632083700197
  --set schemes.control_aware.s3=53.86375657638109
pareto_front:
- trial: 488
  k: 0.9450046336164587
  eta0: 3.2345692823283057
  s2: 12.905967720015722
  s3: 58.24957515228912
  f1: 2.5589011123460543
  f2: 6.6349337099010555
  p99: 5.02583832809247
  fallen: 0.0
- trial: 427
  k: 0.9216091146745895
  eta0: 3.7055478953001826
  s2: 12.090843272548975
  s3: 56.753206903482514
  f1: 2.5617023380031805
  f2: 6.150636473683057
  p99: 5.04318819152081
  fallen: 0.0
- trial: 486
  k: 0.9481939110526046
  eta0: 3.916240607776719
  s2: 13.197433295066402
  s3: 57.68510959567885
  f1: 2.5619878887899366
  f2: 5.766976710344318
  p99: 5.0424405096443845
  fallen: 0.0
- trial: 492
  k: 0.9594204656832231
  eta0: 3.6915555236611812
  s2: 12.984795444386714
  s3: 58.159685725393516
  f1: 2.5619991943513103
  f2: 5.563009540405853
  p99: 5.043689688065515
  fallen: 0.0
- trial: 477
  k: 0.9980544507228994
  eta0: 4.5955051202911115
  s2: 13.778632083700197
  s3: 53.86375657638109
  f1: 2.567974212341353
  f2: 5.460660284083965
  p99: 5.03651254673826
  fallen: 0.0
- trial: 460
  k: 0.9615108386732607
  eta0: 4.924038498069604
  s2: 13.253349170771447
  s3: 53.98836024255591
  f1: 2.5714331441776808
  f2: 5.29291649948571
  p99: 4.930896205262097
  fallen: 0.0
- trial: 341
  k: 0.8767692490636408
  eta0: 4.841891581773087
  s2: 16.479405483335213
  s3: 54.2405322270338
  f1: 2.571821213582148
  f2: 5.290981707179402
  p99: 5.00330485898263
  fallen: 0.0
- trial: 471
  k: 0.9592068616500485
  eta0: 5.1221896535548
  s2: 12.850756321591136
  s3: 55.246238782561804
  f1: 2.5817067219322265
  f2: 5.290261073792159
  p99: 5.025227774243528
  fallen: 0.0
