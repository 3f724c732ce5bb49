# Issue 11's conversion study on validation tasks: the bonus fading linearly from the first success to the switch-off.
#   mkdir -p runs/conv/anneal && cp runs/paper/encoder.pt runs/conv/anneal/   # optional: reuse the paper grid's encoder
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_anneal.yaml --out runs/conv/anneal
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
bonus_kwargs: {success_anneal: true}
