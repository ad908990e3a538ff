# README "Beyond the paper": every scheme at N = 25, 30, 35 with the fading redrawn every 10 ms,
# 500 episodes, seed 2024, plus CICA re-learned for this channel (`cosim tune
# scenarios/n30.yaml --set channel.fading_model=block --set channel.fading_coherence_ms=10
# --study n30-coh10 --sampler-seed 1`, results/tune-n30-coh10/chosen.yaml).
#   cosim sweep sweeps/coherence10-densities.yaml
scenario: [scenarios/n25.yaml, scenarios/n30.yaml, scenarios/n35.yaml]
schemes: [no_interference, cica, coh10_tuned, fixed, rr5, rr10, mpr]
episodes: 500
seed: 2024
set: {channel.fading_model: block, channel.fading_coherence_ms: 10}
policies:
  coh10_tuned: {k: 0.18198771635273997, eta0: 30.975549097754822}
