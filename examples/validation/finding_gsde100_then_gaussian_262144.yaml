# Issue 11's study on validation tasks, nineteenth round: gSDE's noise held for about an episode
# (100 steps) until the first success, as in the eighteenth round (finding_gsde100_then1_262144.yaml,
# which found the reward in more runs than the reference and whose early finders converted
# less), and from the first success on the plain Gaussian policy (GaussianOnSuccess: the same
# mean action, a state-independent std started at the root-mean-square of gSDE's over the
# rollout of the first success) instead of gSDE with fresh noise at every step. It tests whether
# gSDE's state-dependent variance is what converts less. Every run repeats the eighteenth
# round's run of the same task and seed up to its first success; the same for both methods.
#   mkdir -p runs/conv19/gsde100_then_gaussian_262144 && cp docs/results/paper-trpo/encoder.pt runs/conv19/gsde100_then_gaussian_262144/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_gsde100_then_gaussian_262144.yaml --out runs/conv19/gsde100_then_gaussian_262144 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
total_steps: 262144
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
gaussian_on_success: {}
algo_kwargs: {use_sde: true, sde_sample_freq: 100, policy_kwargs: {log_std_init: -1.27}}
