# Issue 11's conversion study on validation tasks: self-imitation (64 steps after every update, as
# conversion_sil64) together with policy and value networks of 128-128 units (the preset: SB3's
# 64-64). The diagnosis found the mean action failing where the sampled actions succeed (the pusher
# slides off the object): a finer push may need a larger network.
#   mkdir -p runs/conv04/sil64_net128 && cp docs/results/paper-trpo/encoder.pt runs/conv04/sil64_net128/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_net128.yaml --out runs/conv04/sil64_net128
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
algo_kwargs: {policy_kwargs: {net_arch: [128, 128]}}
self_imitation: {n_updates: 64}
