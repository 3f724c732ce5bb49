# Issue 11's conversion study on validation tasks, thirteenth round: a longer discount horizon, a
# screen for finding the reward early (as the tenth and twelfth rounds). gamma = 0.995 instead of
# SB3's 0.99 (a horizon of about 200 steps instead of 100, against 100-step episodes whose
# truncations SB3 bootstraps), so a rare latent reached late in an episode, and the goal, pay
# more at its start. The seventh round's setting
# (examples/validation/conversion_sil64_after128.yaml) otherwise. Latent and the oracle, at
# 102,400 steps per run: compare their first successes up to 102,400 steps with the seventh
# round's runs.
#   mkdir -p runs/conv13/gamma0995 && cp docs/results/paper-trpo/encoder.pt runs/conv13/gamma0995/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_after128_gamma0995.yaml --out runs/conv13/gamma0995 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
total_steps: 102400
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
algo_kwargs: {gamma: 0.995}
