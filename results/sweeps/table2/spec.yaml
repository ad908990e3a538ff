name: table2
scenario:
- scenarios/n25.yaml
- scenarios/n30.yaml
- scenarios/n35.yaml
schemes:
- no_interference
- cica
- fixed
- rr5
- rr10
- mpr
- cica_tuned
episodes: 500
seed: 2024
policies:
  cica_tuned:
    scheme: cica
    k: 0.40937138529380235
    eta0: 137.74708040324188
task_episodes: 25
