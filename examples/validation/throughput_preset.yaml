# Issue 10's learning check, the reference arm: the preset's per-run settings (8 envs x 256 steps) on
# 6 validation tasks x 6 seeds, latent bonus. With --preset paper (TRPO) or paper-ppo (PPO):
#   mkdir -p runs/tv/trpo-preset && cp docs/results/paper-trpo/encoder.pt runs/tv/trpo-preset/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/throughput_preset.yaml --out runs/tv/trpo-preset
methods: [latent]
n_new: 6
seeds: 6
task_set: validation
