# Issue 11's conversion study on validation tasks, eighth round: the seventh round's 8 x 128 rollouts
# after the first success (examples/validation/conversion_sil64_after128.yaml) with the policy's
# action std capped at 0.5 from the first success on (MaxActionStd). In the seventh round every run
# that converted kept its std under 0.5, and runs whose std grew to 1.3-3.8 never repeated a success.
# Every run takes the reference's steps up to its first success, so the two pair.
#   mkdir -p runs/conv05/sil64_after128_std05 && cp docs/results/paper-trpo/encoder.pt runs/conv05/sil64_after128_std05/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_after128_std05.yaml --out runs/conv05/sil64_after128_std05
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
action_std_cap: {max_std: 0.5, n_successes: 1}
