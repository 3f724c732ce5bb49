# Issue 11's study on validation tasks, twenty-fourth round: the twenty-first round's setting
# (gSDE every 4 steps until the first success, the plain Gaussian policy after it,
# self-imitation, 8 x 128 rollouts and target_kl 0.1 after the first success) with RE3's
# novelty model (k-NN distance in a random encoder's space, `density: re3`) over each state
# bonus's own phi(s) instead of the VAE: latent's z, the oracle's o_0. The question is the
# gSDE-4 500k grid's: RE3 over the full state solves as many runs as the VAE over z (29 and 30
# of 50; 14 and 14 of 36 in round 21). If RE3 over z solves more than both, the learnt latent
# adds to a k-NN bonus what it adds to the VAE's; if not, the estimator, not phi, is what
# counts here. The reference is round 21
# (docs/results/conversion-validation/v0.4-r21-gsde4_then_gaussian_262144-<method>). One
# folder per method, latent first:
#   for m in latent oracle; do
#     mkdir -p runs/conv24/re3_over_phi-$m && cp docs/results/paper-trpo/encoder.pt runs/conv24/re3_over_phi-$m/
#     sb3-latent-bonus benchmark --preset paper --config examples/validation/re3_over_z_gsde4_then_gaussian_262144.yaml --methods $m --out runs/conv24/re3_over_phi-$m --jobs 2
#   done
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
total_steps: 262144
bonus_kwargs: {density: re3}
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
gaussian_on_success: {}
algo_kwargs: {use_sde: true, sde_sample_freq: 4, policy_kwargs: {log_std_init: -1.27}}
