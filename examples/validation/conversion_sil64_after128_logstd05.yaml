# Issue 11's conversion study on validation tasks, tenth round: a screen for finding the reward
# early. Within a task, runs that find the reward before 50k steps convert far more often than later
# finders (benchmarks/first_success.py on docs/results/paper-trpo-sil-500k), so this round asks
# whether a wider initial action distribution finds it sooner: the seventh round's setting
# (examples/validation/conversion_sil64_after128.yaml) with policy_kwargs log_std_init=0.5 (action
# std 1.65 at the start instead of 1.0), at 102,400 steps per run (50 updates). Compare the runs'
# first successes up to 102,400 steps with the seventh round's, whose runs are identical up to there
# except for the initial std.
#   mkdir -p runs/conv10/logstd05 && cp docs/results/paper-trpo/encoder.pt runs/conv10/logstd05/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_after128_logstd05.yaml --out runs/conv10/logstd05 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
total_steps: 102400
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
algo_kwargs: {policy_kwargs: {log_std_init: 0.5}}
