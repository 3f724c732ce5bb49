# Issue 11's conversion study on validation tasks: refit normaliser + fading bonus.
#   mkdir -p runs/conv/refit_anneal && cp runs/paper/encoder.pt runs/conv/refit_anneal/   # optional: reuse the paper grid's encoder
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_refit_anneal.yaml --out runs/conv/refit_anneal
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
bonus_kwargs: {normalize: refit, success_anneal: true}
