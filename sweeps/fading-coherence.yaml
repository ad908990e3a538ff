# README "Beyond the paper": block fading redrawn every k TTIs (channel.fading_coherence_ms),
# N = 30. The coherence table (40 episodes, seed 7; 0 = static for the episode), the default
# static channel over 500 episodes (seed 2024) and the channel without fading
# (channel.fading=none, item 2 of "Where ours departs").
#   cosim sweep sweeps/fading-coherence.yaml
scenario: scenarios/n30.yaml
schemes: [fixed, cica, mpr]
cells:
  coherence:
    episodes: 40
    seed: 7
    grid: {channel.fading_coherence_ms: [1, 10, 100, 1000, 0]}
  static_500:
    episodes: 500
    seed: 2024
    set: {channel.fading_coherence_ms: 0}
  no_fading:
    episodes: 40
    seed: 7
    set: {channel.fading: none}
