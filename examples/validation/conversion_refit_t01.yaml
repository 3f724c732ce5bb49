# Issue 11's conversion study on validation tasks: refit normaliser + bonus off at 1% success.
#   mkdir -p runs/conv/refit_t01 && cp runs/paper/encoder.pt runs/conv/refit_t01/   # optional: reuse the paper grid's encoder
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_refit_t01.yaml --out runs/conv/refit_t01
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
success_threshold: 0.01
bonus_kwargs: {normalize: refit}
