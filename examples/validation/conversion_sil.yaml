# Issue 11's conversion study on validation tasks: self-imitation of successful episodes
# (SelfImitationCallback with its defaults: 4 steps of 256 stored transitions after every update,
# Adam at 3e-4) added to every run; every other setting is the paper preset's.
#   mkdir -p runs/conv04/sil && cp docs/results/paper-trpo/encoder.pt runs/conv04/sil/   # the paper grid's encoder
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil.yaml --out runs/conv04/sil
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
self_imitation: {}
