# Issue 11's study on validation tasks, twentieth round (d): the sixteenth round's reference
# (finding_reference_262144.yaml: the Gaussian policy, self-imitation, 8 x 128 rollouts and
# target_kl 0.1 after the first success, the setting of the fifth TRPO 500k grid) for the
# full-state bonus and no bonus, which the validation rounds had not run: the bar's 2x terms
# read on the validation tasks without gSDE. The same tasks and seeds as latent's and the
# oracle's reference runs.
#   mkdir -p runs/conv20/reference_262144_baselines && cp docs/results/paper-trpo/encoder.pt runs/conv20/reference_262144_baselines/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_reference_262144_baselines.yaml --out runs/conv20/reference_262144_baselines --jobs 2
methods: [full, none]
n_new: 6
seeds: 6
task_set: validation
total_steps: 262144
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
