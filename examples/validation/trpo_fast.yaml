# The opt-in fast TRPO settings (FAST_SETTINGS) on validation tasks (ids from 2,000,000), latent
# and oracle, 4 tasks x 3 seeds; compare with trpo_before.yaml (docs: "Experiments", Throughput).
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/trpo_fast.yaml --out runs/validation/trpo-fast
methods: [latent, oracle]
n_new: 4
seeds: 3
task_set: validation
n_envs: 16
n_steps: 128
algo_kwargs: {batch_size: 512, fisher_subsample: 5}
