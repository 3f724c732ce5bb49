# Issue 10's learning check, half the critic's epochs: the preset's per-run settings with 10 critic
# updates per rollout (sb3-contrib's default) instead of 20, on the same 6 validation tasks x 6 seeds
# as throughput_preset.yaml, latent bonus. TRPO only (PPO has no critic epochs of its own):
#   mkdir -p runs/tv/trpo-critic10 && cp docs/results/paper-trpo/encoder.pt runs/tv/trpo-critic10/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/throughput_critic10.yaml --out runs/tv/trpo-critic10
methods: [latent]
n_new: 6
seeds: 6
task_set: validation
algo_kwargs: {n_critic_updates: 10}
