# The `paper` preset at 500k steps per run with examples/paper_sil_after128_kl01_500k.yaml's
# settings (self-imitation of successful episodes, 8 envs x 128 steps and TRPO's target_kl
# 0.1 from the first success on) and gSDE: exploration noise drawn as a linear function of the
# policy's last hidden layer, held for 100 steps until the first success and drawn at every
# step after it (SettingsOnSuccess's sde_sample_freq), log_std_init -1.27 (a fresh policy's
# action std about 1.0 on the pusher, as the Gaussian policy's; benchmarks/gsde_std.py).
# The same settings for every run of every method. Chosen on the validation tasks (eighteenth
# round, docs "Experiments"): at 262,144 steps it found the reward in more runs than the
# reference (latent 22 of 36 against 18, the oracle 25 against 16), solved as many or more
# (8 against 8, 5 against 4) and raised the mean final success (0.348 against 0.264, 0.283
# against 0.190).
# First sitting (2026-12-19): latent and the oracle only (--methods latent,oracle, into
# runs/paper-gsde100-then1-500k-lo), 80 of 100 runs, tasks 1,000,000-1,000,007: more runs found
# the reward than with the Gaussian grid (latent 32 of 40 against 20) and fewer were solved
# (14 against 16; the oracle 10 against 17). Not taken further (docs "Experiments").
# Every finished run's results.json is committed in
# docs/results/paper-trpo-gsde100-then1-500k/runs/; to resume, copy them in and run:
#   mkdir -p runs/paper-gsde100-then1-500k && cp docs/results/paper-trpo/encoder.pt runs/paper-gsde100-then1-500k/
#   cp -r docs/results/paper-trpo-gsde100-then1-500k/runs runs/paper-gsde100-then1-500k/   # to resume
#   sb3-latent-bonus benchmark --preset paper --config examples/paper_gsde100_then1_500k.yaml --out runs/paper-gsde100-then1-500k --jobs 2
total_steps: 500000
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1, sde_sample_freq: 1}}
algo_kwargs: {use_sde: true, sde_sample_freq: 100, policy_kwargs: {log_std_init: -1.27}}
