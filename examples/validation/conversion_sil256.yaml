# Issue 11's conversion study on validation tasks: self-imitation of successful episodes
# (SelfImitationCallback, 256 steps of 256 stored transitions after every update:
# about one per 8 env steps; Adam at 3e-4) added to every run; every other setting is the paper preset's.
#   mkdir -p runs/conv04/sil256 && cp docs/results/paper-trpo/encoder.pt runs/conv04/sil256/   # the paper grid's encoder
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil256.yaml --out runs/conv04/sil256
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
self_imitation: {n_updates: 256}
