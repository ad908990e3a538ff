name: ar1-densities
scenario:
- scenarios/n25.yaml
- scenarios/n30.yaml
- scenarios/n35.yaml
schemes:
- no_interference
- cica
- ar1_tuned
- fixed
- rr5
- rr10
- mpr
episodes: 200
seed: 2024
set:
  channel.fading_model: ar1
  channel.doppler_hz: 60.0
policies:
  ar1_tuned:
    scheme: cica
    k: 0.10255519532764121
    eta0: 95.72184018774888
task_episodes: 25
