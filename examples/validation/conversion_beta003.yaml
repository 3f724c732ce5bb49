# Issue 11's conversion study on validation tasks: a smaller bonus weight, beta = 0.03 instead of 0.1 (the bonus competes less with the task reward).
#   mkdir -p runs/conv/beta003 && cp docs/results/paper-trpo/encoder.pt runs/conv/beta003/   # optional: reuse the paper grid's encoder
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_beta003.yaml --out runs/conv/beta003
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
beta: 0.03
