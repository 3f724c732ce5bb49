# Issue 11's study on validation tasks, seventeenth round: does exploration noise that holds
# still for about an episode (SB3's generalized state-dependent exploration, gSDE) keep the
# runs finding and turn found rewards into varied pushes? In the sixteenth round
# (finding_reference_262144.yaml) latent stopped finding after 147,200 steps and the final
# policies of the stalled runs either never touched o_0 or pushed it far but no closer to the
# goal (benchmarks/final_pushes.py). This round is that reference with gSDE: noise weights
# drawn again every 100 steps of a rollout and at its start (about once an episode, out of
# step with the episodes' starts), and log_std_init -1.27, which gives the fresh policy an
# action std of about 1.0 over the pusher's states, the reference's (SB3's default
# log_std_init 0 would give about 3.6; benchmarks/gsde_std.py), the same for both methods.
#   mkdir -p runs/conv17/gsde100_262144 && cp docs/results/paper-trpo/encoder.pt runs/conv17/gsde100_262144/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_gsde100_262144.yaml --out runs/conv17/gsde100_262144 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
total_steps: 262144
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
algo_kwargs: {use_sde: true, sde_sample_freq: 100, policy_kwargs: {log_std_init: -1.27}}
