# The `paper-ppo` preset at 500k steps per run with self-imitation of successful episodes added to
# every run of every method (SelfImitationCallback, 256 steps after every update: on the validation
# tasks 6 of the 8 PPO pairs that found the reward ended higher with it, none lower; 64 steps
# changed nothing measurable; docs "Experiments"). The TRPO twin is examples/paper_sil_500k.yaml.
# 350 runs: 49,291 s of run time on this machine, about 6.8 h two at a time on 2 cores (runs with
# successes to imitate took 75-335 s, and 146-492 s on a task nearly every run solves at once;
# runs without 53-116 s; on 2026-12-14's faster machine up to 165 s and 32-53 s), with
# self-imitation's steps through autograd; they are cheaper since (hand-written gradient, fused
# Adam; docs "Experiments", Throughput). Resumable over several sittings; every run's
# results.json is in docs/results/paper-ppo-sil-500k/runs/.
#   mkdir -p runs/paper-ppo-sil-500k && cp docs/results/paper-trpo/encoder.pt runs/paper-ppo-sil-500k/
#   cp -r docs/results/paper-ppo-sil-500k/runs runs/paper-ppo-sil-500k/   # to resume
#   sb3-latent-bonus benchmark --preset paper-ppo --config examples/paper_ppo_sil_500k.yaml --out runs/paper-ppo-sil-500k --jobs 2
total_steps: 500000
self_imitation: {n_updates: 256}
