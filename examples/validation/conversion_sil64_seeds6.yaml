# Issue 11's conversion study on validation tasks, seventh round: the reference (self-imitation of 64
# steps, otherwise the paper preset) on seeds 0-5 instead of 0-1, so that a change which leaves every
# run alone until its first success (the rollout schedule) pairs with 36 runs per method.
# Seeds 0-1 are the sixth round's runs (docs/results/conversion-validation/v0.4-lean-sil64).
#   mkdir -p runs/conv05/sil64_seeds6 && cp docs/results/paper-trpo/encoder.pt runs/conv05/sil64_seeds6/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_seeds6.yaml --out runs/conv05/sil64_seeds6
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
self_imitation: {n_updates: 64}
