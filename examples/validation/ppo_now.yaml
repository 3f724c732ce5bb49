# Validation of the throughput defaults (issue 10) with PPO: the paper-ppo preset's per-run
# settings on validation tasks, latent and oracle, 4 tasks x 3 seeds.
#   sb3-latent-bonus benchmark --preset paper-ppo --config examples/validation/ppo_now.yaml --out runs/validation/ppo-now
methods: [latent, oracle]
n_new: 4
seeds: 3
task_set: validation
