# Issue 11's study on validation tasks, eighteenth round (begun 2026-12-19: 27 of 72 runs,
# their results.json in docs/results/conversion-validation/v0.4-r18-gsde100_then1_262144/runs/;
# to resume, copy that runs/ folder into the --out folder below first): gSDE's noise held for
# about an episode until the first success (as finding_gsde100_262144.yaml, which found the
# reward in more runs than the reference for both methods and solved none) and drawn every
# step from the first success on (SettingsOnSuccess's sde_sample_freq), so that the pushes
# that reached the goal are learnt under noise that averages out within an episode. Every run
# repeats finding_gsde100_262144.yaml's run of the same task and seed up to its first success;
# the same for both methods.
#   mkdir -p runs/conv18/gsde100_then1_262144 && cp docs/results/paper-trpo/encoder.pt runs/conv18/gsde100_then1_262144/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_gsde100_then1_262144.yaml --out runs/conv18/gsde100_then1_262144 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
total_steps: 262144
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1, sde_sample_freq: 1}}
algo_kwargs: {use_sde: true, sde_sample_freq: 100, policy_kwargs: {log_std_init: -1.27}}
