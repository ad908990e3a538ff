name: fading-coherence
scenario: scenarios/n30.yaml
schemes:
- fixed
- cica
- mpr
cells:
  coherence:
    episodes: 40
    seed: 7
    zip:
      channel.fading_model:
      - block
      - block
      - block
      - block
      - static
      channel.fading_coherence_ms:
      - 1
      - 10
      - 100
      - 1000
      - 0
  static_500:
    episodes: 500
    seed: 2024
    set:
      channel.fading_model: static
  no_fading:
    episodes: 40
    seed: 7
    set:
      channel.fading: none
task_episodes: 25
