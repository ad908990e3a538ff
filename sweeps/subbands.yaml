# docs/subbands.md: joint sub-band and power allocation (issue 16, the paper's future work).
# K sub-bands over the paper's 3 MHz (radio.subbands) x N subnetworks, every allocator of
# scenarios/subbands-n30.yaml with fixed 1 mW or CICA power, static and AR(1) 60 Hz fading,
# 20 episodes x 4000 steps, seed 2024. K = 1 is the single shared band (no allocator to run).
# Beyond N = 35 the hall grows to keep N = 35's density (the densest of the paper's Table II):
# side 20 m x sqrt(N / 35), 21.38 m at N = 40 and 26.19 m at N = 60.
#   cosim sweep sweeps/subbands.yaml
name: subbands
scenario: scenarios/subbands-n30.yaml
episodes: 20
seed: 2024
task_episodes: 10
grid:
  channel.fading_model: [static, ar1]
zip:
  deployment.subnetworks: [20, 30, 40, 60]
  deployment.area_m: [[20, 20], [20, 20], [21.38, 21.38], [26.19, 26.19]]
set: {channel.doppler_hz: 60.0, channel.fading_generator: stream}   # the numpy fading draws these results were made with
cells:
  single:
    set: {radio.subbands: 1}
    schemes: [no_interference, fixed, cica]
  split:
    grid: {radio.subbands: [2, 3, 4]}
    schemes: [fixed, cica, fixed_random, random, sequential_greedy, sisa, colouring,
              least_interfered, sisa_cica, control_aware]
