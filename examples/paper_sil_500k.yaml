# The `paper` preset at 500k steps per run with self-imitation of successful episodes added to
# every run of every method (SelfImitationCallback, 64 steps after every update: the best of the
# four settings tried on the validation tasks, docs "Experiments"). Without the self_imitation
# line this is examples/paper_500k.yaml, and a run takes the same steps as there until its first
# successful episode ends.
#   mkdir -p runs/paper-sil-500k && cp docs/results/paper-trpo/encoder.pt runs/paper-sil-500k/
#   sb3-latent-bonus benchmark --preset paper --config examples/paper_sil_500k.yaml --out runs/paper-sil-500k --jobs 2
total_steps: 500000
self_imitation: {n_updates: 64}
