# Issue 11's conversion study on validation tasks: self-imitation (64 steps after every update, as
# conversion_sil64) together with the bonus switched off at 0.01 success (the preset: 10%): does
# imitating the found push hold it once the bonus that found it is gone?
#   mkdir -p runs/conv04/sil64_t01 && cp docs/results/paper-trpo/encoder.pt runs/conv04/sil64_t01/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_t01.yaml --out runs/conv04/sil64_t01
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
success_threshold: 0.01
self_imitation: {n_updates: 64}
