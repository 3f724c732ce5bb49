# The `paper` preset at 500k steps per run with examples/paper_gsde100_then_gaussian_500k.yaml's
# settings (self-imitation of successful episodes, 8 envs x 128 steps and TRPO's target_kl 0.1
# from the first success on, gSDE until the first success and the plain Gaussian policy after
# it, a fresh policy's action std about 1.0) except that gSDE draws its exploration noise every
# 4 steps instead of holding it for 100 (a whole episode). The same settings for every run of
# every method. From the twenty-first validation round (docs "Experiments"): noise drawn every 4
# steps leaves latent most of its solves (14 of 36 runs against 17) and takes half of no bonus's
# (6 against 11); the full state's 8 (10).
# One folder per method (a --methods subset needs its own --out; run latent and none first):
#   for m in latent none full oracle action_entropy rnd re3; do
#     mkdir -p runs/paper-gsde4-then-gaussian-500k-$m && cp docs/results/paper-trpo/encoder.pt runs/paper-gsde4-then-gaussian-500k-$m/
#     sb3-latent-bonus benchmark --preset paper --config examples/paper_gsde4_then_gaussian_500k.yaml --methods $m --out runs/paper-gsde4-then-gaussian-500k-$m --jobs 2
#   done
# (to resume a method from committed runs, copy docs/results/paper-trpo-gsde4-then-gaussian-500k-<method>/runs/* into its runs/ first)
total_steps: 500000
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
gaussian_on_success: {}
algo_kwargs: {use_sde: true, sde_sample_freq: 4, policy_kwargs: {log_std_init: -1.27}}
