# Issue 11's study on validation tasks, fifteenth round: the per-refit normaliser
# (finding_refit.yaml) over 12 seeds at 102,400 steps, to set beside
# finding_reference_seeds12.yaml. Seeds 0-5 are finding_refit.yaml's runs (copy them in).
#   mkdir -p runs/conv15/refit_seeds12 && cp docs/results/paper-trpo/encoder.pt runs/conv15/refit_seeds12/
#   cp -r docs/results/conversion-validation/v0.4-r15-refit/runs runs/conv15/refit_seeds12/   # seeds 0-5
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_refit_seeds12.yaml --out runs/conv15/refit_seeds12 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 12
task_set: validation
total_steps: 102400
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
bonus_kwargs: {normalize: refit}
