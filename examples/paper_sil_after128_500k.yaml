# The `paper` preset at 500k steps per run with self-imitation of successful episodes (64 steps after
# every update, as examples/paper_sil_500k.yaml) and rollouts of 8 envs x 128 steps from the first
# successful episode on (RolloutLengthOnSuccess; 8 x 256 before it), for every run of every method.
# On the validation tasks (seventh round, docs "Experiments") 128 steps after the first success
# raised the runs that found the reward a little for both latent and the oracle; 64 did not.
# 350 runs, about 3.5 h two at a time on this machine; resumable over several sittings, and every
# finished run's results.json is kept in docs/results/paper-trpo-sil-after128-500k/runs/.
#   mkdir -p runs/paper-sil-after128-500k && cp docs/results/paper-trpo/encoder.pt runs/paper-sil-after128-500k/
#   cp -r docs/results/paper-trpo-sil-after128-500k/runs runs/paper-sil-after128-500k/   # to resume
#   sb3-latent-bonus benchmark --preset paper --config examples/paper_sil_after128_500k.yaml --out runs/paper-sil-after128-500k --jobs 2
total_steps: 500000
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
