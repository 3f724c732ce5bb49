# The `paper` preset at 500k steps per run with self-imitation of successful episodes (64 steps after
# every update), rollouts of 8 envs x 128 steps from the first successful episode on, and TRPO's
# step target_kl 0.1 from the first success on (SettingsOnSuccess; the preset's 0.02 before it),
# for every run of every method. On the validation tasks (fourteenth round, docs "Experiments")
# target_kl 0.1 after the first success raised latent's finders (pairs higher / lower 8 / 2,
# solved 5 -> 8 of 36) and left the oracle's level within the noise of float rounding (4 / 3,
# solved 1 -> 2); 0.05 gave 7 / 2 and 5 / 2.
# Every run matches examples/paper_sil_after128_500k.yaml's step for step up to its first
# success, so the two grids compare run by run (benchmarks/paired.py).
# Complete (350 runs); every run's results.json is kept in
# docs/results/paper-trpo-sil-after128-kl01-500k/runs/; to rerun or resume, copy them in and run:
#   mkdir -p runs/paper-sil-after128-kl01-500k && cp docs/results/paper-trpo/encoder.pt runs/paper-sil-after128-kl01-500k/
#   cp -r docs/results/paper-trpo-sil-after128-kl01-500k/runs runs/paper-sil-after128-kl01-500k/   # to resume
#   sb3-latent-bonus benchmark --preset paper --config examples/paper_sil_after128_kl01_500k.yaml --out runs/paper-sil-after128-kl01-500k --jobs 2
total_steps: 500000
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
