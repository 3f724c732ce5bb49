# Issue 11's conversion study on validation tasks, with PPO: the paper-ppo preset as it is: the pair of conversion_ppo_sil64.
#   mkdir -p runs/conv04/ppo_base && cp docs/results/paper-trpo/encoder.pt runs/conv04/ppo_base/   # the paper grids' encoder
#   sb3-latent-bonus benchmark --preset paper-ppo --config examples/validation/conversion_ppo_base.yaml --out runs/conv04/ppo_base
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
