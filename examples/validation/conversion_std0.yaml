# Issue 11's conversion study on validation tasks: the paper preset's own settings.
#   mkdir -p runs/conv/std0 && cp runs/paper/encoder.pt runs/conv/std0/   # optional: reuse the paper grid's encoder
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_std0.yaml --out runs/conv/std0
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
