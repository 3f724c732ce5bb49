# Issue 11's conversion study on validation tasks, eleventh round: a screen for finding the reward
# early with a smaller latent. The seventh round's setting (examples/validation/conversion_sil64_after128.yaml)
# with an encoder whose z has 2 entries instead of 4 (encoder_kwargs latent_dim=2; the oracle's o_0
# has 2), trained by the grid itself on the paper preset's prior tasks (10 x 100k scripted steps,
# 60 epochs), latent only (the oracle does not read the encoder), at 102,400 steps per run. Compare
# the runs' first successes up to 102,400 steps with the control, conversion_sil64_after128_latent4.yaml
# (a fresh encoder of the default size on the same prior tasks).
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_after128_latent2.yaml --out runs/conv11/latent2 --jobs 2
methods: [latent]
n_new: 6
seeds: 6
task_set: validation
total_steps: 102400
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
encoder_kwargs: {latent_dim: 2}
