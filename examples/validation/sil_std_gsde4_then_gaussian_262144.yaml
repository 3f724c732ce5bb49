# Issue 11's study on validation tasks, twenty-third round (run 2026-12-22 for latent and 8 of
# none's runs, not taken: the std widened, latent's finders ended lower in 17 of 27 pairs): the
# twenty-first round's setting with self-imitation fitting the Gaussian's log_std too
# (SelfImitationCallback(train_log_std=True), SIL's own loss), for every method alike. The
# gSDE-4 500k grid's diagnosis: latent's finders that hold a partial success (0.29-0.69) reach
# the goal only through their noise (the mean action in 0 of 20 episodes); after the switch to
# the Gaussian their std grows (task 1,000,002, seeds 0, 2, 3: to 2.37, 2.55 and 2.16 within 150k
# steps, while success rose) and ends at 0.23-0.97, the solved runs' at 0.04-0.08. Fitting
# log_std to the kept successes pulls it towards their spread around the mean action instead.
# The third round tried this with the Gaussian policy throughout (163,840 steps: latent's
# finders 0.53 -> 0.29, the oracle's 0.28 -> 0.33; not taken). The reference is round 21
# (docs/results/conversion-validation/v0.4-r21-gsde4_then_gaussian_262144-<method>). One
# folder per method, latent and none first (the bar's 2x term):
#   for m in latent none full oracle; do
#     mkdir -p runs/conv23/sil_std-$m && cp docs/results/paper-trpo/encoder.pt runs/conv23/sil_std-$m/
#     sb3-latent-bonus benchmark --preset paper --config examples/validation/sil_std_gsde4_then_gaussian_262144.yaml --methods $m --out runs/conv23/sil_std-$m --jobs 2
#   done
methods: [latent, oracle, full, none]
n_new: 6
seeds: 6
task_set: validation
total_steps: 262144
self_imitation: {n_updates: 64, train_log_std: true}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
gaussian_on_success: {}
algo_kwargs: {use_sde: true, sde_sample_freq: 4, policy_kwargs: {log_std_init: -1.27}}
