# Issue 11's conversion study on validation tasks: self-imitation of successful episodes
# (SelfImitationCallback, 64 steps of 256 stored transitions after every update,
# fitting log_std too as SIL's loss does; Adam at 3e-4) added to every run; every other setting is the paper preset's.
#   mkdir -p runs/conv04/sil64std && cp docs/results/paper-trpo/encoder.pt runs/conv04/sil64std/   # the paper grid's encoder
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64std.yaml --out runs/conv04/sil64std
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
self_imitation: {n_updates: 64, train_log_std: true}
