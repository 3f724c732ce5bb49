# Issue 11's conversion study on validation tasks: self-imitation of successful episodes
# (SelfImitationCallback, 64 steps of 256 stored transitions after every update: about one per 32 env
# steps, as SIL's A2C took one per 20; Adam at 3e-4) added to every run; otherwise the paper preset.
#   mkdir -p runs/conv04/sil64 && cp docs/results/paper-trpo/encoder.pt runs/conv04/sil64/   # the paper grid's encoder
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64.yaml --out runs/conv04/sil64
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
self_imitation: {n_updates: 64}
