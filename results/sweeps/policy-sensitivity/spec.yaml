name: policy-sensitivity
scenario: scenarios/n30.yaml
schemes:
- learned
- paper
- fixed
- rr10
episodes: 100
seed: 2024
task_episodes: 25
cells:
  density:
    grid:
      deployment.subnetworks:
      - 20
      - 25
      - 30
      - 35
      - 40
      - 45
  density_50:
    set:
      deployment.min_ap_distance_m: 1.8
    grid:
      deployment.subnetworks:
      - 50
  fading_model:
    zip:
      channel.fading_model:
      - static
      - block
      - ar1
      channel.fading_coherence_ms:
      - 0
      - 10
      - 0
      channel.doppler_hz:
      - 0.0
      - 0.0
      - 10.0
  doppler:
    set:
      channel.fading_model: ar1
    grid:
      channel.doppler_hz:
      - 1.0
      - 10.0
      - 50.0
      - 200.0
  block_coherence:
    set:
      channel.fading_model: block
    grid:
      channel.fading_coherence_ms:
      - 1
      - 10
      - 100
      - 1000
  packet_size:
    grid:
      traffic.packet_bytes:
      - 64
      - 128
      - 256
  relearned_density:
    schemes:
    - relearned
    - learned
    - paper
    grid:
      deployment.subnetworks:
      - 20
      - 45
  relearned_ar1:
    schemes:
    - relearned
    - learned
    - paper
    set:
      channel.fading_model: ar1
      channel.doppler_hz: 50.0
  relearned_block:
    schemes:
    - relearned
    - learned
    - paper
    set:
      channel.fading_model: block
      channel.fading_coherence_ms: 10
policies:
  learned:
    scheme: cica
    train:
      set:
        deployment.subnetworks: 30
    trials: 200
    episodes: 20
    startup_trials: 10
    ei_candidates: 24
    k_range:
    - 0
    - 1
    eta0_range:
    - 0
    - 200
    train_seed: null
    sampler_seed: 1
  paper:
    scheme: cica
    k: 0.12
    eta0: 56.0
  relearned:
    scheme: cica
    train: cell
    trials: 50
    episodes: 10
    startup_trials: 10
    ei_candidates: 24
    k_range:
    - 0
    - 1
    eta0_range:
    - 0
    - 200
    train_seed: null
    sampler_seed: 1
