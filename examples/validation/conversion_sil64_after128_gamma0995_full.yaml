# Issue 11's conversion study on validation tasks, thirteenth round: gamma = 0.995 at the preset's
# 163,840 steps per run. The screen at 102,400 steps (conversion_sil64_after128_gamma0995.yaml)
# found the reward sooner than the seventh round in several latent runs; this runs the same 72
# runs (identical up to 102,400 steps) to the seventh round's budget, so their final successes
# compare with examples/validation/conversion_sil64_after128.yaml's.
#   mkdir -p runs/conv13/gamma0995_full && cp docs/results/paper-trpo/encoder.pt runs/conv13/gamma0995_full/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_after128_gamma0995_full.yaml --out runs/conv13/gamma0995_full --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
algo_kwargs: {gamma: 0.995}
