# docs/what-moves.md#fading-coherence: block fading redrawn every k TTIs (channel.fading_model: block,
# channel.fading_coherence_ms: k),
# N = 30. The coherence table (40 episodes, seed 7; static = for the whole episode), the default
# static channel over 500 episodes (seed 2024) and the channel without fading
# (channel.fading=none, item 2 of "Where ours departs").
#   cosim sweep sweeps/fading-coherence.yaml
scenario: scenarios/n30.yaml
schemes: [fixed, cica, mpr]
set: {channel.fading_generator: stream}   # the numpy fading draws these results were made with
cells:
  coherence:                     # block fading every k ms; the last point: static
    episodes: 40
    seed: 7
    zip:
      channel.fading_model: [block, block, block, block, static]
      channel.fading_coherence_ms: [1, 10, 100, 1000, 0]
  static_500:
    episodes: 500
    seed: 2024
    set: {channel.fading_model: static}
  no_fading:
    episodes: 40
    seed: 7
    set: {channel.fading: none}
