# Issue 11's conversion study on validation tasks: self-imitation (64 steps after every update, as
# conversion_sil64) together with beta 0.3 (the preset: 0.1). At 500k steps a third of the latent
# runs never find the reward; a stronger bonus may find it in more runs, and self-imitation may
# hold what a stronger bonus would otherwise pull the policy away from.
#   mkdir -p runs/conv04/sil64_beta03 && cp docs/results/paper-trpo/encoder.pt runs/conv04/sil64_beta03/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_beta03.yaml --out runs/conv04/sil64_beta03
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
beta: 0.3
self_imitation: {n_updates: 64}
