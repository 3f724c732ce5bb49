# Issue 11's conversion study on validation tasks: self-imitation (64 steps after every update, as
# conversion_sil64) together with GAE lambda 1.0 (the preset: sb3-contrib's 0.95). A larger lambda
# carries a found reward's credit further back along the push with less reliance on the critic,
# which estimates a return that is mostly bonus.
#   mkdir -p runs/conv04/sil64_lambda1 && cp docs/results/paper-trpo/encoder.pt runs/conv04/sil64_lambda1/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_lambda1.yaml --out runs/conv04/sil64_lambda1
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
algo_kwargs: {gae_lambda: 1.0}
self_imitation: {n_updates: 64}
