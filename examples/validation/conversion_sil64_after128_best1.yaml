# Issue 11's conversion study on validation tasks, ninth round: the seventh round's setting
# (self-imitation of 64 steps, 8 x 128 rollouts after the first success;
# examples/validation/conversion_sil64_after128.yaml) imitating only the 1 kept episode(s) of the
# highest task return (SelfImitationCallback(keep_best=1)) instead of every successful one.
# Every run takes the seventh round's steps up to its first success, so the two pair run by run.
#   mkdir -p runs/conv09/best1 && cp docs/results/paper-trpo/encoder.pt runs/conv09/best1/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_after128_best1.yaml --out runs/conv09/best1 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
self_imitation: {n_updates: 64, keep_best: 1}
rollout_schedule: {n_steps: 128}
