# examples/paper_gsde4_then_gaussian_500k.yaml's grid with 10 seeds per task instead of 5: the
# same settings for every run of every method; seeds 0-4 are the committed runs of that grid
# (copied in, so only seeds 5-9 run). The question is how far the first two terms of issue
# 11's bar (latent solves >= 60% of runs, >= 0.9x the oracle), met at 60% (CI 50-70%) and
# 1.07x with 5 seeds, hold on 100 runs. One folder per method (latent, the oracle and none ran):
#   for m in latent oracle none; do
#     mkdir -p runs/paper-gsde4-then-gaussian-500k-seeds10-$m/runs && cp docs/results/paper-trpo/encoder.pt runs/paper-gsde4-then-gaussian-500k-seeds10-$m/
#     cp -r docs/results/paper-trpo-gsde4-then-gaussian-500k-$m/runs/* runs/paper-gsde4-then-gaussian-500k-seeds10-$m/runs/
#     sb3-latent-bonus benchmark --preset paper --config examples/paper_gsde4_then_gaussian_500k_seeds10.yaml --methods $m --out runs/paper-gsde4-then-gaussian-500k-seeds10-$m --jobs 2
#   done
seeds: 10
total_steps: 500000
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
gaussian_on_success: {}
algo_kwargs: {use_sde: true, sde_sample_freq: 4, policy_kwargs: {log_std_init: -1.27}}
