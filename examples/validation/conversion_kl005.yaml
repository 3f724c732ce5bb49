# Issue 11's conversion study on validation tasks: larger TRPO steps, target_kl = 0.05 instead of 0.02.
#   mkdir -p runs/conv/kl005 && cp docs/results/paper-trpo/encoder.pt runs/conv/kl005/   # optional: reuse the paper grid's encoder
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_kl005.yaml --out runs/conv/kl005
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
algo_kwargs: {target_kl: 0.05}
