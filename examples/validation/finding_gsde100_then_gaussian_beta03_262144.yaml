# Issue 11's study on validation tasks, twentieth round (c): the nineteenth round's setting
# (finding_gsde100_then_gaussian_262144.yaml) with the bonus weight beta 0.3 instead of 0.1, for
# every state-bonus method alike (no bonus does not read beta: its runs are round 20 (a)'s).
# With gSDE's held noise no bonus finds and solves about as often as the full state; a stronger
# bonus tests whether latent's bonus then explores where noise alone does not. Beta 0.3 was
# tried once, under the Gaussian policy with self-imitation (fifth round: it raised the oracle
# and left latent level or lower).
# Latent first, into its own folder (a --methods subset needs its own --out):
#   mkdir -p runs/conv20/gsde100_then_gaussian_beta03_262144-latent && cp docs/results/paper-trpo/encoder.pt runs/conv20/gsde100_then_gaussian_beta03_262144-latent/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_gsde100_then_gaussian_beta03_262144.yaml --methods latent --out runs/conv20/gsde100_then_gaussian_beta03_262144-latent --jobs 2
# then both (copy latent's runs/ folders in first):
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_gsde100_then_gaussian_beta03_262144.yaml --out runs/conv20/gsde100_then_gaussian_beta03_262144 --jobs 2
methods: [latent, full]
n_new: 6
seeds: 6
task_set: validation
total_steps: 262144
beta: 0.3
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
gaussian_on_success: {}
algo_kwargs: {use_sde: true, sde_sample_freq: 100, policy_kwargs: {log_std_init: -1.27}}
