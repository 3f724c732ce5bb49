# Issue 11's conversion study on validation tasks, seventh round: the reference (self-imitation of 64
# steps, otherwise the paper preset; examples/validation/conversion_sil64_seeds6.yaml) with rollouts
# of 8 envs x 128 steps from the first successful episode on (RolloutLengthOnSuccess; 8 x 256
# before it). Every run takes the reference's steps up to its first success, so the two pair.
#   mkdir -p runs/conv05/sil64_after128 && cp docs/results/paper-trpo/encoder.pt runs/conv05/sil64_after128/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_after128.yaml --out runs/conv05/sil64_after128
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
