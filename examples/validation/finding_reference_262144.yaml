# Issue 11's study on validation tasks, sixteenth round: does finding the reward stall after
# about 100k steps, and does a density over the whole run's latents keep it going?
# In the 500k TRPO grid (docs/results/paper-trpo-sil-after128-kl01-500k) 22 of latent's 25
# finders and 30 of the oracle's 31 first reached the goal by 130k steps; in the 370k steps
# after that, three and one more runs did. The fifteenth round screened history=4096 at 102,400
# steps, before that stall, so this round runs the grid's setting (this file) and the same with
# history=4096 (finding_history4096_262144.yaml) for 262,144 steps (128 updates of 2,048 steps
# before the first success), the same for both methods. Every run repeats the fourteenth
# round's run of the same task and seed (v0.4-r14-kl01_after) for its first 163,840 steps.
#   mkdir -p runs/conv16/reference_262144 && cp docs/results/paper-trpo/encoder.pt runs/conv16/reference_262144/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_reference_262144.yaml --out runs/conv16/reference_262144 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
total_steps: 262144
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
