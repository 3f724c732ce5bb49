# Issue 11's study on validation tasks, fifteenth round, the second step: the per-refit bonus
# normaliser (normalize="refit"), which found the reward in a few more runs of both methods than
# the reference by 102,400 steps (finding_refit.yaml), at the preset's 163,840 steps, to compare
# finds and solved runs with the fourteenth round's runs of the same setting without it
# (docs/results/conversion-validation/v0.4-r14-kl01_after, 163,840 steps).
#   mkdir -p runs/conv15/refit_163840 && cp docs/results/paper-trpo/encoder.pt runs/conv15/refit_163840/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_refit_163840.yaml --out runs/conv15/refit_163840 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
bonus_kwargs: {normalize: refit}
