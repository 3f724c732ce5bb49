# The `paper-ppo` preset at 500k steps per run with self-imitation of successful episodes added to
# every run of every method (SelfImitationCallback, 256 steps after every update: on the validation
# tasks 6 of the 8 PPO pairs that found the reward ended higher with it, none lower; 64 steps
# changed nothing measurable; docs "Experiments"). The TRPO twin is examples/paper_sil_500k.yaml.
# 350 runs, about 1 h 50 min two at a time on this machine; resumable over several sittings.
#   mkdir -p runs/paper-ppo-sil-500k && cp docs/results/paper-trpo/encoder.pt runs/paper-ppo-sil-500k/
#   sb3-latent-bonus benchmark --preset paper-ppo --config examples/paper_ppo_sil_500k.yaml --out runs/paper-ppo-sil-500k --jobs 2
total_steps: 500000
self_imitation: {n_updates: 256}
