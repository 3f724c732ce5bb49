# Issue 11's conversion study on validation tasks: bonus off at 5% success (the preset: 10%, conversion_t01: 1%).
#   mkdir -p runs/conv/t005 && cp docs/results/paper-trpo/encoder.pt runs/conv/t005/   # optional: reuse the paper grid's encoder
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_t005.yaml --out runs/conv/t005
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
success_threshold: 0.05
