study: n30-fallen
storage: sqlite:///results/tune-n30-fallen-then-cost/study.db
paths: relative to the directory cosim tune ran in
scheme: cica
objectives: fallen-then-cost
objectives_description: f1 = share of plants whose mean LQR cost exceeds metrics.diverged_cost,
  f2 = mean of the per-plant mean LQR costs of the other plants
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
  - policy: trial 45
    kind: front
    trial: 45
    k: 0.23183779760969955
    eta0: 63.758181134809874
    episodes: 60
    seed: 2026
    p99: 92998036.47936937
    median: 15.02711721483201
    mean: 1584916.0229501633
    fallen_share: 0.023333333333333334
    failure_rate: 0.38402430555555556
  - policy: trial 119
    kind: front
    trial: 119
    k: 0.2938411500238507
    eta0: 30.990644747403888
    episodes: 60
    seed: 2026
    p99: 91096507.50070095
    median: 3.616846094701229
    mean: 1722415.5184530418
    fallen_share: 0.023333333333333334
    failure_rate: 0.10346638888888889
  - policy: trial 187
    kind: front
    trial: 187
    k: 0.4760820063976092
    eta0: 16.37289891697102
    episodes: 60
    seed: 2026
    p99: 95633869.37413318
    median: 3.2818842414023157
    mean: 1888308.290922566
    fallen_share: 0.028333333333333332
    failure_rate: 0.06649152777777778
  - policy: trial 23
    kind: front
    trial: 23
    k: 0.44101869097063484
    eta0: 18.601298661476307
    episodes: 60
    seed: 2026
    p99: 95616576.20062667
    median: 3.356865938569806
    mean: 1559937.0164885332
    fallen_share: 0.02666666666666667
    failure_rate: 0.07653097222222222
  - policy: trial 48
    kind: front
    trial: 48
    k: 0.23544326850098918
    eta0: 23.25735163347133
    episodes: 60
    seed: 2026
    p99: 95569169.14132224
    median: 2.7908781604995228
    mean: 1915940.5808446025
    fallen_share: 0.02666666666666667
    failure_rate: 0.041765833333333335
  - policy: trial 105
    kind: front
    trial: 105
    k: 0.24965089996598
    eta0: 20.931187226271454
    episodes: 60
    seed: 2026
    p99: 96424540.40361264
    median: 2.7117777146798057
    mean: 1855502.073606535
    fallen_share: 0.02666666666666667
    failure_rate: 0.04125555555555555
  - policy: trial 125
    kind: front
    trial: 125
    k: 0.25389986703741907
    eta0: 19.69368895897131
    episodes: 60
    seed: 2026
    p99: 95470961.5625277
    median: 2.68197999601455
    mean: 1904431.557399109
    fallen_share: 0.029444444444444443
    failure_rate: 0.038191944444444445
  - policy: trial 165
    kind: front
    trial: 165
    k: 0.345150988083869
    eta0: 11.567524859342717
    episodes: 60
    seed: 2026
    p99: 96417215.94950126
    median: 2.5455309436268676
    mean: 2436687.1820253436
    fallen_share: 0.043333333333333335
    failure_rate: 0.03760638888888889
  - policy: trial 131
    kind: front
    trial: 131
    k: 0.3403958522898316
    eta0: 12.019071367855318
    episodes: 60
    seed: 2026
    p99: 96046961.96840018
    median: 2.562487278636797
    mean: 2298467.1382665397
    fallen_share: 0.04388888888888889
    failure_rate: 0.03792902777777778
  - policy: trial 130
    kind: front
    trial: 130
    k: 0.3261189614764595
    eta0: 11.244449399491726
    episodes: 60
    seed: 2026
    p99: 95616576.20062667
    median: 2.508676835890986
    mean: 2408312.3959998954
    fallen_share: 0.04611111111111111
    failure_rate: 0.040945277777777775
  - policy: trial 38
    kind: front
    trial: 38
    k: 0.36185503871916236
    eta0: 10.659237927933688
    episodes: 60
    seed: 2026
    p99: 97720818.0379652
    median: 2.526704967633018
    mean: 2439029.399443452
    fallen_share: 0.045
    failure_rate: 0.039588333333333336
  - policy: trial 114
    kind: front
    trial: 114
    k: 0.5589140529467951
    eta0: 7.041925449500963
    episodes: 60
    seed: 2026
    p99: 97091648.50812677
    median: 2.4552983647630677
    mean: 2575722.495477869
    fallen_share: 0.05388888888888889
    failure_rate: 0.045692222222222224
  - policy: trial 150
    kind: front
    trial: 150
    k: 0.61051215282103
    eta0: 5.552023492173789
    episodes: 60
    seed: 2026
    p99: 97884843.18022473
    median: 2.4220194568912343
    mean: 3088919.8851050334
    fallen_share: 0.06
    failure_rate: 0.05060527777777778
  - policy: trial 107
    kind: front
    trial: 107
    k: 0.5890552433003307
    eta0: 5.4253847986975146
    episodes: 60
    seed: 2026
    p99: 97720496.91324712
    median: 2.415946101504561
    mean: 3112920.409133176
    fallen_share: 0.058333333333333334
    failure_rate: 0.050208611111111114
  - policy: trial 15
    kind: front
    trial: 15
    k: 0.4963469211639051
    eta0: 3.8731800396850105
    episodes: 60
    seed: 2026
    p99: 101248654.90606438
    median: 2.3842454780753775
    mean: 3953019.942334052
    fallen_share: 0.06888888888888889
    failure_rate: 0.057660277777777776
  - policy: trial 169
    kind: front
    trial: 169
    k: 0.3707797352472025
    eta0: 0.18766901200571828
    episodes: 60
    seed: 2026
    p99: 104377456.00269349
    median: 2.345932278980169
    mean: 6292175.468015281
    fallen_share: 0.07777777777777778
    failure_rate: 0.07205305555555555
  - policy: trial 85
    kind: front
    trial: 85
    k: 0.6478468914686437
    eta0: 0.4933843944139529
    episodes: 60
    seed: 2026
    p99: 104217325.07681358
    median: 2.3440726247653036
    mean: 6492621.813094564
    fallen_share: 0.07722222222222222
    failure_rate: 0.0747748611111111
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
  trial: 23
  k: 0.44101869097063484
  eta0: 18.601298661476307
  p99_training: 94734941.79783899
p99_training: null
f1: null
f2: null
complete_trials: 200
saturation:
  objectives: fallen-then-cost
  saturated_trials: 200
  complete_trials: 200
  share_threshold: 0.01
  fallen_cost: 1000.0
  warning: 'training p99 saturates: 200 of 200 complete trials lost more than 1% of
    their plants (mean LQR cost > diverged_cost = 1000), so their p99 is a fallen
    plant''s cost; the fallen-then-cost objectives do not, but training''s choice
    (lowest p99) is noise: trust the validation table'
warnings:
- 'training p99 saturates: 200 of 200 complete trials lost more than 1% of their plants
  (mean LQR cost > diverged_cost = 1000), so their p99 is a fallen plant''s cost;
  the fallen-then-cost objectives do not, but training''s choice (lowest p99) is noise:
  trust the validation table'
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
- trial: 45
  k: 0.23183779760969955
  eta0: 63.758181134809874
  f1: 0.021666666666666667
  f2: 15.44657416214659
  p99: 97081744.3257369
  fallen: 0.021666666666666667
- trial: 119
  k: 0.2938411500238507
  eta0: 30.990644747403888
  f1: 0.023333333333333334
  f2: 6.771454758153333
  p99: 94766549.25345866
  fallen: 0.023333333333333334
- trial: 187
  k: 0.4760820063976092
  eta0: 16.37289891697102
  f1: 0.025
  f2: 5.1509885875553945
  p99: 97195805.56816727
  fallen: 0.025
- trial: 23
  k: 0.44101869097063484
  eta0: 18.601298661476307
  f1: 0.02666666666666667
  f2: 4.607154543555638
  p99: 94734941.79783899
  fallen: 0.02666666666666667
- trial: 48
  k: 0.23544326850098918
  eta0: 23.25735163347133
  f1: 0.028333333333333332
  f2: 4.503043484676057
  p99: 97595213.12462856
  fallen: 0.028333333333333332
- trial: 105
  k: 0.24965089996598
  eta0: 20.931187226271454
  f1: 0.03
  f2: 4.148821643598635
  p99: 97195805.56816727
  fallen: 0.03
- trial: 125
  k: 0.25389986703741907
  eta0: 19.69368895897131
  f1: 0.03333333333333333
  f2: 3.6852813802565763
  p99: 94754406.12498555
  fallen: 0.03333333333333333
- trial: 165
  k: 0.345150988083869
  eta0: 11.567524859342717
  f1: 0.03833333333333333
  f2: 3.2725742934832613
  p99: 96897578.49833076
  fallen: 0.03833333333333333
- trial: 131
  k: 0.3403958522898316
  eta0: 12.019071367855318
  f1: 0.041666666666666664
  f2: 3.193324725867052
  p99: 95114643.59459737
  fallen: 0.041666666666666664
- trial: 130
  k: 0.3261189614764595
  eta0: 11.244449399491726
  f1: 0.043333333333333335
  f2: 3.0365429377027455
  p99: 95114643.59459737
  fallen: 0.043333333333333335
- trial: 38
  k: 0.36185503871916236
  eta0: 10.659237927933688
  f1: 0.045
  f2: 3.0208170014895135
  p99: 95163272.9102402
  fallen: 0.045
- trial: 114
  k: 0.5589140529467951
  eta0: 7.041925449500963
  f1: 0.05333333333333334
  f2: 3.0091305501819328
  p99: 96851964.62749712
  fallen: 0.05333333333333334
- trial: 150
  k: 0.61051215282103
  eta0: 5.552023492173789
  f1: 0.056666666666666664
  f2: 2.8159024974067983
  p99: 97807452.59657635
  fallen: 0.056666666666666664
- trial: 107
  k: 0.5890552433003307
  eta0: 5.4253847986975146
  f1: 0.058333333333333334
  f2: 2.674483989158728
  p99: 97573747.91371891
  fallen: 0.058333333333333334
- trial: 15
  k: 0.4963469211639051
  eta0: 3.8731800396850105
  f1: 0.06166666666666667
  f2: 2.624915895062463
  p99: 97807452.59657635
  fallen: 0.06166666666666667
- trial: 169
  k: 0.3707797352472025
  eta0: 0.18766901200571828
  f1: 0.065
  f2: 2.614901054976092
  p99: 101910010.05420059
  fallen: 0.065
- trial: 85
  k: 0.6478468914686437
  eta0: 0.4933843944139529
  f1: 0.06666666666666667
  f2: 2.5563865774998384
  p99: 100339162.24867626
  fallen: 0.06666666666666667
