# Issue 11's conversion study on validation tasks: the bonus normalised by the last refit's spread only.
#   mkdir -p runs/conv/refit && cp runs/paper/encoder.pt runs/conv/refit/   # optional: reuse the paper grid's encoder
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_refit.yaml --out runs/conv/refit
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
bonus_kwargs: {normalize: refit}
