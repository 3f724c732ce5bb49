# Issue 11's study on validation tasks, fifteenth round, the third step: how far two draws of
# one setting differ in finding the reward. The grid's setting (examples/paper_sil_after128_kl01_500k.yaml)
# with no change, 12 seeds at 102,400 steps: seeds 0-5 repeat the fourteenth round's runs up to
# 102,400 steps (the same first successes; a check), seeds 6-11 are a second draw of 36 runs per
# method. finding_refit_seeds12.yaml is the per-refit normaliser over the same 12 seeds.
#   mkdir -p runs/conv15/reference_seeds12 && cp docs/results/paper-trpo/encoder.pt runs/conv15/reference_seeds12/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_reference_seeds12.yaml --out runs/conv15/reference_seeds12 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 12
task_set: validation
total_steps: 102400
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
