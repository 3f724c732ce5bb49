# Issue 11's conversion study on validation tasks: bonus off at 1% success (the first success once 100 episodes were seen).
#   mkdir -p runs/conv/t01 && cp runs/paper/encoder.pt runs/conv/t01/   # optional: reuse the paper grid's encoder
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_t01.yaml --out runs/conv/t01
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
success_threshold: 0.01
