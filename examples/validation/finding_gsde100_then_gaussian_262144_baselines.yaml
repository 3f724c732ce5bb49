# Issue 11's study on validation tasks, twentieth round (a): the nineteenth round's setting
# (finding_gsde100_then_gaussian_262144.yaml: gSDE held for 100 steps until the first success,
# the plain Gaussian policy after it, self-imitation, 8 x 128 rollouts and target_kl 0.1 after
# the first success) for the full-state bonus and no bonus, which the validation rounds had not
# run: how far the 500k grid's finding (full state and none gain as much from gSDE as latent)
# shows on the validation tasks, the bar's 2x terms read there. The same settings as latent's
# and the oracle's runs of the nineteenth round.
#   mkdir -p runs/conv20/gsde100_then_gaussian_262144_baselines && cp docs/results/paper-trpo/encoder.pt runs/conv20/gsde100_then_gaussian_262144_baselines/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_gsde100_then_gaussian_262144_baselines.yaml --out runs/conv20/gsde100_then_gaussian_262144_baselines --jobs 2
methods: [full, none]
n_new: 6
seeds: 6
task_set: validation
total_steps: 262144
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
gaussian_on_success: {}
algo_kwargs: {use_sde: true, sde_sample_freq: 100, policy_kwargs: {log_std_init: -1.27}}
