# Issue 11's conversion study on validation tasks, sixth round: self-imitation of 64 steps after every
# update with rollouts of 8 envs x 128 steps (preset: 8 x 256), so a run takes twice as many TRPO
# updates (and imitation rounds) per env step. The runs found to convert were still climbing
# at the end of their budget; this asks whether more, smaller updates convert them sooner.
#   mkdir -p runs/conv04/sil64_8x128 && cp docs/results/paper-trpo/encoder.pt runs/conv04/sil64_8x128/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_8x128.yaml --out runs/conv04/sil64_8x128
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
n_steps: 128
self_imitation: {n_updates: 64}
