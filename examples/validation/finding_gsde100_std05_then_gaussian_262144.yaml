# Issue 11's study on validation tasks, twentieth round (b): the nineteenth round's setting with
# half gSDE's initial noise: log_std_init -1.96, a fresh policy's action std 0.50 on the pusher
# instead of 1.00 (python benchmarks/gsde_std.py --log-std-init -1.27 -1.96). With gSDE the
# full-state bonus and no bonus find and solve the reward about as often as latent at 500k
# steps: the held noise alone explores the pusher. Less of it tests whether latent's bonus then
# finds what noise alone does not (the bar's 2x terms), for latent, the full state and none,
# the same settings for all three.
#   mkdir -p runs/conv20/gsde100_std05_then_gaussian_262144 && cp docs/results/paper-trpo/encoder.pt runs/conv20/gsde100_std05_then_gaussian_262144/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_gsde100_std05_then_gaussian_262144.yaml --out runs/conv20/gsde100_std05_then_gaussian_262144 --jobs 2
methods: [latent, full, none]
n_new: 6
seeds: 6
task_set: validation
total_steps: 262144
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
gaussian_on_success: {}
algo_kwargs: {use_sde: true, sde_sample_freq: 100, policy_kwargs: {log_std_init: -1.96}}
