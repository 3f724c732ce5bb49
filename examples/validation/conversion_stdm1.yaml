# Issue 11's conversion study on validation tasks: policy_kwargs log_std_init=-1 (action std 0.37 at the start).
#   mkdir -p runs/conv/stdm1 && cp runs/paper/encoder.pt runs/conv/stdm1/   # optional: reuse the paper grid's encoder
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_stdm1.yaml --out runs/conv/stdm1
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
algo_kwargs: {policy_kwargs: {log_std_init: -1.0}}
