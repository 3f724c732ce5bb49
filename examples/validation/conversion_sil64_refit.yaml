# Issue 11's conversion study on validation tasks: self-imitation (64 steps after every update, as
# conversion_sil64) together with the per-refit bonus normaliser (as conversion_refit), which finds
# the reward about twice as often but, alone, lets the bonus win more often after it.
#   mkdir -p runs/conv04/sil64_refit && cp docs/results/paper-trpo/encoder.pt runs/conv04/sil64_refit/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_refit.yaml --out runs/conv04/sil64_refit
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
bonus_kwargs: {normalize: refit}
self_imitation: {n_updates: 64}
