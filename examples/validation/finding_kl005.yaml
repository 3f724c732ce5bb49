# Issue 11's study on validation tasks, fifteenth round: a screen for finding the reward, not for
# converting it. Half of latent's 500k runs never reach the goal, and fourteen rounds changed
# nothing that made latent (or the oracle) find it in more runs. Every run here has the grid's
# setting (examples/paper_sil_after128_kl01_500k.yaml: self-imitation of 64 steps, 8 x 128
# rollouts and target_kl 0.1 from the first success on) plus the one change below, at 102,400
# steps per run (50 updates), the same for both methods; count the runs that reach the goal by
# then against the fourteenth round's runs of that setting (docs/results/conversion-validation/
# v0.4-r14-kl01_after, identical to this setting up to their first success).
# The change: TRPO target_kl 0.05 from the start (the preset's 0.02), 0.1 after the first success
# as in the grid; larger steps before the first success.
#   mkdir -p runs/conv15/kl005 && cp docs/results/paper-trpo/encoder.pt runs/conv15/kl005/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_kl005.yaml --out runs/conv15/kl005 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
total_steps: 102400
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
algo_kwargs: {target_kl: 0.05}
