# The paper's future work: how sensitive is the trained CICA policy to differences in density
# and channel model between training and testing? The policy is learned once at N = 30 on the
# default channel (the paper's study: 200 trials x 20 episodes, MOTPE, lowest p99 on the
# Pareto front) and evaluated at N = 20 ... 50 and under other channel models (fading model,
# Doppler, block-fading coherence, packet size), beside the paper's (0.12, 56), fixed power and
# round robin (I = 10). At a few test conditions a policy re-learned there (a smaller budget:
# 50 trials x 10 episodes) shows what transfer loses.
# Needs the scenario keys channel.fading_model (static | block | ar1) and channel.doppler_hz.
#   cosim sweep sweeps/policy-sensitivity.yaml               (full; docs/sweeps.md#policy-sensitivity: the budget)
#   cosim sweep sweeps/policy-sensitivity.yaml --smoke       (seconds: checks the whole spec)
scenario: scenarios/n30.yaml
schemes: [learned, paper, fixed, rr10]
set: {channel.fading_generator: stream}   # the numpy fading draws these results were made with
episodes: 100
seed: 2024
task_episodes: 25
policies:
  learned:
    train: {set: {deployment.subnetworks: 30}}
    trials: 200
    episodes: 20
    sampler_seed: 1
  paper: {k: 0.12, eta0: 56}
  relearned:                     # learned again at each point where it is used
    train: cell
    trials: 50
    episodes: 10
    sampler_seed: 1
cells:
  density:
    grid: {deployment.subnetworks: [20, 25, 30, 35, 40, 45]}
  density_50:                    # 50 APs 2 m apart do not fit by sequential rejection
    set: {deployment.min_ap_distance_m: 1.8}   # sampling (27 % of the episodes fail): 1.8 m
    grid: {deployment.subnetworks: [50]}
  fading_model:                  # block: redrawn every 10 ms; ar1: Doppler 10 Hz
    zip:
      channel.fading_model: [static, block, ar1]
      channel.fading_coherence_ms: [0, 10, 0]
      channel.doppler_hz: [0.0, 0.0, 10.0]
  doppler:
    set: {channel.fading_model: ar1}
    grid: {channel.doppler_hz: [1.0, 10.0, 50.0, 200.0]}
  block_coherence:
    set: {channel.fading_model: block}
    grid: {channel.fading_coherence_ms: [1, 10, 100, 1000]}
  packet_size:
    grid: {traffic.packet_bytes: [64, 128, 256]}
  relearned_density:
    schemes: [relearned, learned, paper]
    grid: {deployment.subnetworks: [20, 45]}
  relearned_ar1:
    schemes: [relearned, learned, paper]
    set: {channel.fading_model: ar1, channel.doppler_hz: 50.0}
  relearned_block:
    schemes: [relearned, learned, paper]
    set: {channel.fading_model: block, channel.fading_coherence_ms: 10}
