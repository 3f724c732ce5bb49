# Validation of the throughput defaults (issue 10): the paper preset's per-run settings on
# validation tasks (ids from 2,000,000), latent and oracle, 4 tasks x 3 seeds.
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/trpo_now.yaml --out runs/validation/trpo-now
methods: [latent, oracle]
n_new: 4
seeds: 3
task_set: validation
