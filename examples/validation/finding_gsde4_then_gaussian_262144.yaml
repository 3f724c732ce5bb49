# Issue 11's study on validation tasks, twenty-first round (a): the nineteenth round's setting
# (gSDE until the first success, the plain Gaussian policy after it, self-imitation, 8 x 128
# rollouts and target_kl 0.1 after the first success) with gSDE's noise drawn every 4 steps
# instead of held for 100 (a whole episode). The question is the bar's 2x terms: round 20 (d)
# found that noise held for an episode is what lets no bonus find the reward (none solves 1 of
# 36 runs without gSDE, 11 with it), and round 17 that latent finds as often with noise drawn
# every 4 steps (24 of 36 runs against 22). Noise that changes within an episode may give a
# bonus its reach without giving noise alone a whole episode's push. Every method alike, one
# folder per method (run none first: if it finds as often as with gSDE-100 the rest is moot):
#   for m in none latent full oracle; do
#     mkdir -p runs/conv21/gsde4_then_gaussian_262144-$m && cp docs/results/paper-trpo/encoder.pt runs/conv21/gsde4_then_gaussian_262144-$m/
#     sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_gsde4_then_gaussian_262144.yaml --methods $m --out runs/conv21/gsde4_then_gaussian_262144-$m --jobs 2
#   done
methods: [latent, oracle, full, none]
n_new: 6
seeds: 6
task_set: validation
total_steps: 262144
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
gaussian_on_success: {}
algo_kwargs: {use_sde: true, sde_sample_freq: 4, policy_kwargs: {log_std_init: -1.27}}
