# Issue 11's study on validation tasks, sixteenth round: the grid's setting plus the VAE refit
# on the latest rollout and a uniform sample of 4,096 latents of all earlier rollouts
# (BonusModel history=4096), for 262,144 steps per run, the same for both methods. Compare the
# runs that reach the goal, and when, with finding_reference_262144.yaml (its comment says why).
#   mkdir -p runs/conv16/history4096_262144 && cp docs/results/paper-trpo/encoder.pt runs/conv16/history4096_262144/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_history4096_262144.yaml --out runs/conv16/history4096_262144 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
total_steps: 262144
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
bonus_kwargs: {history: 4096}
