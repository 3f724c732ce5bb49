# Issue 11's conversion study on validation tasks: self-imitation (64 steps after every update, as
# conversion_sil64) together with TRPO's target_kl 0.05 (as conversion_kl005; the preset: 0.02):
# larger policy steps, so that a run that has started to convert gets there in fewer updates.
#   mkdir -p runs/conv04/sil64_kl005 && cp docs/results/paper-trpo/encoder.pt runs/conv04/sil64_kl005/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_kl005.yaml --out runs/conv04/sil64_kl005
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
algo_kwargs: {target_kl: 0.05}
self_imitation: {n_updates: 64}
