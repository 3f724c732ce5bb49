# Issue 11's conversion study on validation tasks: the binary reward (1 per step inside the goal circle) instead of the linear one (1 - d/delta).
#   mkdir -p runs/conv/binary && cp docs/results/paper-trpo/encoder.pt runs/conv/binary/   # optional: reuse the paper grid's encoder
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_binary.yaml --out runs/conv/binary
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
env_kwargs: {reward_type: binary}
