# Issue 11's conversion study on validation tasks, thirteenth round: longer rollouts until the
# first success, a screen for finding the reward early (as the tenth and twelfth rounds). The sixth
# round found that 8 x 128 rollouts throughout convert what is found but find the reward in fewer
# runs; this asks the converse: do 8 x 512 rollouts (twice the preset's 8 x 256, so half as many
# updates, each on twice the samples) until the first success find it in more runs? From the first
# success on, the seventh round's 8 x 128 (examples/validation/conversion_sil64_after128.yaml).
# Latent and the oracle, at 102,400 steps per run: compare their first successes up to 102,400
# steps with the seventh round's runs.
#   mkdir -p runs/conv13/512after128 && cp docs/results/paper-trpo/encoder.pt runs/conv13/512after128/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_512after128.yaml --out runs/conv13/512after128 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
total_steps: 102400
n_steps: 512
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
