# Issue 11's conversion study on validation tasks, with PPO, thirteenth round: the reference row.
# The paper-ppo 500k grid's setting (self-imitation of 256 steps after every update), run again
# with today's code on 8 seeds (conversion_ppo_sil256.yaml ran 2 seeds with the code of
# 2026-12-14), to compare with conversion_ppo_sil256_lr1e3.yaml.
#   mkdir -p runs/conv13/ppo_sil256 && cp docs/results/paper-trpo/encoder.pt runs/conv13/ppo_sil256/
#   sb3-latent-bonus benchmark --preset paper-ppo --config examples/validation/conversion_ppo_sil256_seeds8.yaml --out runs/conv13/ppo_sil256 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 8
task_set: validation
self_imitation: {n_updates: 256}
