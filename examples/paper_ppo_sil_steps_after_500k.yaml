# The `paper-ppo` preset at 500k steps per run with self-imitation of successful episodes (256 steps
# after every update, as examples/paper_ppo_sil_500k.yaml) and larger PPO steps from the first
# success on: learning rate 1e-3 and clip range 0.4 (SettingsOnSuccess; SB3's 3e-4 and 0.2 before
# it), for every run of every method. On the validation tasks (fourteenth round, docs
# "Experiments") the runs that found the reward ended higher with it for both latent and the
# oracle (pairs higher / lower 8 / 3 each) and the oracle solved 2 of 48 runs, none before.
# Every run matches examples/paper_ppo_sil_500k.yaml's step for step up to its first success, so
# the two grids compare run by run (benchmarks/paired.py). 350 runs, about 6 h two at a time on 2
# cores, resumable over several sittings: 26 done (task 1,000,000), their results.json kept in
# docs/results/paper-ppo-sil-steps-after-500k/runs/; to resume, copy them in and run:
#   mkdir -p runs/paper-ppo-sil-steps-after-500k && cp docs/results/paper-trpo/encoder.pt runs/paper-ppo-sil-steps-after-500k/
#   cp -r docs/results/paper-ppo-sil-steps-after-500k/runs runs/paper-ppo-sil-steps-after-500k/   # to resume
#   sb3-latent-bonus benchmark --preset paper-ppo --config examples/paper_ppo_sil_steps_after_500k.yaml --out runs/paper-ppo-sil-steps-after-500k --jobs 2
total_steps: 500000
self_imitation: {n_updates: 256}
success_settings: {settings: {learning_rate: 0.001, clip_range: 0.4}}
