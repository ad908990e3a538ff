# docs/what-moves.md#time-correlated-fading: every scheme at N = 25, 30, 35 under time-correlated Rayleigh
# fading, AR(1) with Jakes' rho = J0(2 pi f_d T) at f_d = 60 Hz (3 m/s at the paper's 6 GHz;
# rho = 0.965 per 1 ms TTI), 200 episodes, seed 2024, plus CICA re-learned for this channel
# (results/tune-n30-ar1, made by
#   cosim tune scenarios/n30.yaml --set channel.fading_model=ar1 --set channel.doppler_hz=60
#     --set channel.fading_generator=stream
#     --study n30-ar1 --out results/tune-n30-ar1 --sampler-seed 1 --jobs 2).
#   cosim sweep sweeps/ar1-densities.yaml
scenario: [scenarios/n25.yaml, scenarios/n30.yaml, scenarios/n35.yaml]
schemes: [no_interference, cica, ar1_tuned, fixed, rr5, rr10, mpr]
episodes: 200
seed: 2024
set: {channel.fading_model: ar1, channel.doppler_hz: 60.0,
     channel.fading_generator: stream}   # the numpy draws these results were made with
policies:
  ar1_tuned: {k: 0.10255519532764121, eta0: 95.72184018774888}   # its validated choice (trial 44)
