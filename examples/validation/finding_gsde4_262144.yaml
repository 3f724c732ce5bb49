# Issue 11's study on validation tasks, seventeenth round, second setting: gSDE with its noise
# weights drawn again every 4 steps (RL Zoo's choice for on-policy gSDE) instead of every 100
# (finding_gsde100_262144.yaml). With noise held for about an episode, the first setting's
# runs reached the goal in more runs than the reference (finding_reference_262144.yaml) but
# their sampled success stayed low, perhaps because a draw held for 100 steps pushes o_0 off
# course. Noise held for 4 steps averages out over an episode more; the same log_std_init -1.27
# (a fresh policy's action std about 1.0 over the pusher's states), the same for both methods.
#   mkdir -p runs/conv17/gsde4_262144 && cp docs/results/paper-trpo/encoder.pt runs/conv17/gsde4_262144/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_gsde4_262144.yaml --out runs/conv17/gsde4_262144 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
total_steps: 262144
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
algo_kwargs: {use_sde: true, sde_sample_freq: 4, policy_kwargs: {log_std_init: -1.27}}
