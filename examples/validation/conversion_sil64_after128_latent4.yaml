# Issue 11's conversion study on validation tasks, eleventh round, the control of
# examples/validation/conversion_sil64_after128_latent2.yaml: the same grid with a freshly trained
# encoder of the default size (z of 4 entries) on the same prior tasks, because a fresh encoder is
# not the committed docs/results/paper-trpo/encoder.pt of the seventh round (its weights differ).
# Latent only, 102,400 steps per run. In the round the encoder was trained beforehand with the call
# the grid makes (train_encoder_files(prior, out, inputs="no-goal", epochs=60)) on the z-of-2 grid's
# prior/ folder and copied into --out with that prior/ folder; run as below, the grid collects the
# same prior tasks and trains it itself.
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_after128_latent4.yaml --out runs/conv11/latent4 --jobs 2
methods: [latent]
n_new: 6
seeds: 6
task_set: validation
total_steps: 102400
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
encoder_kwargs: {latent_dim: 4}
