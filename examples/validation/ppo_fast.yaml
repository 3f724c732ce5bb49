# The opt-in fast PPO settings (FAST_SETTINGS) on validation tasks, latent and oracle, 4 tasks x
# 3 seeds; compare with ppo_before.yaml (docs: "Experiments", Throughput).
#   sb3-latent-bonus benchmark --preset paper-ppo --config examples/validation/ppo_fast.yaml --out runs/validation/ppo-fast
methods: [latent, oracle]
n_new: 4
seeds: 3
task_set: validation
n_envs: 16
n_steps: 128
algo_kwargs: {batch_size: 512}
