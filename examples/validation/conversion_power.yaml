# Issue 11's conversion study on validation tasks: beta decays as 0.1 * (refit + 1) ** -0.5, the first author's schedule.
#   mkdir -p runs/conv/power && cp docs/results/paper-trpo/encoder.pt runs/conv/power/   # optional: reuse the paper grid's encoder
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_power.yaml --out runs/conv/power
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
beta: {type: inverse_power, beta: 0.1, d: 0.5}
