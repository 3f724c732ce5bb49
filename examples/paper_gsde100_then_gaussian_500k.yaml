# The `paper` preset at 500k steps per run with examples/paper_sil_after128_kl01_500k.yaml's
# settings (self-imitation of successful episodes, 8 envs x 128 steps and TRPO's target_kl
# 0.1 from the first success on) and gSDE until the first success: exploration noise drawn as a
# linear function of the policy's last hidden layer, held for 100 steps, log_std_init -1.27 (a
# fresh policy's action std about 1.0 on the pusher, as the Gaussian policy's;
# benchmarks/gsde_std.py); from the first success on the plain Gaussian policy
# (GaussianOnSuccess: the same mean action, a state-independent std started at the
# root-mean-square of gSDE's). The same settings for every run of every method. Chosen on the
# validation tasks (nineteenth round, docs "Experiments").
# A first sitting runs latent and the oracle only, into its own folder (a --methods subset
# needs its own --out):
#   mkdir -p runs/paper-gsde100-then-gaussian-500k-lo && cp docs/results/paper-trpo/encoder.pt runs/paper-gsde100-then-gaussian-500k-lo/
#   sb3-latent-bonus benchmark --preset paper --config examples/paper_gsde100_then_gaussian_500k.yaml --out runs/paper-gsde100-then-gaussian-500k-lo --methods latent,oracle --jobs 2
# the whole grid (copy the finished runs/ folders in first to resume):
#   mkdir -p runs/paper-gsde100-then-gaussian-500k && cp docs/results/paper-trpo/encoder.pt runs/paper-gsde100-then-gaussian-500k/
#   sb3-latent-bonus benchmark --preset paper --config examples/paper_gsde100_then_gaussian_500k.yaml --out runs/paper-gsde100-then-gaussian-500k --jobs 2
total_steps: 500000
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
gaussian_on_success: {}
algo_kwargs: {use_sde: true, sde_sample_freq: 100, policy_kwargs: {log_std_init: -1.27}}
