# Issue 10's learning check, the faster arm: FAST_SETTINGS (16 envs x 128 steps, minibatches of 512) on
# the same 6 validation tasks x 6 seeds as throughput_preset.yaml, latent bonus. With --preset paper or paper-ppo:
#   mkdir -p runs/tv/trpo-fast && cp docs/results/paper-trpo/encoder.pt runs/tv/trpo-fast/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/throughput_fast.yaml --out runs/tv/trpo-fast
methods: [latent]
n_new: 6
seeds: 6
task_set: validation
n_envs: 16
n_steps: 128
algo_kwargs: {batch_size: 512}
