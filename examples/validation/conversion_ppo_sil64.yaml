# Issue 11's conversion study on validation tasks, with PPO: self-imitation (64 steps after every update, the TRPO round's best) added to the paper-ppo preset.
#   mkdir -p runs/conv04/ppo_sil64 && cp docs/results/paper-trpo/encoder.pt runs/conv04/ppo_sil64/   # the paper grids' encoder
#   sb3-latent-bonus benchmark --preset paper-ppo --config examples/validation/conversion_ppo_sil64.yaml --out runs/conv04/ppo_sil64
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
self_imitation: {n_updates: 64}
