# Issue 11's conversion study on validation tasks, with PPO: a stronger self-imitation, 256 steps
# after every update (conversion_ppo_sil64: 64, which changed nothing measurable). PPO's 10 epochs
# of 8 minibatches move the policy much more per update than TRPO's one KL-bounded step, so the
# imitation that held TRPO's found pushes may be too weak for PPO.
# (Measured in the thirteenth round: the opposite. A PPO update moves the
# policy by an approximate KL of about 0.005, a TRPO step by about 0.016: medians over the
# validation runs of the twelfth and thirteenth rounds.)
#   mkdir -p runs/conv04/ppo_sil256 && cp docs/results/paper-trpo/encoder.pt runs/conv04/ppo_sil256/
#   sb3-latent-bonus benchmark --preset paper-ppo --config examples/validation/conversion_ppo_sil256.yaml --out runs/conv04/ppo_sil256
methods: [latent, oracle]
n_new: 6
seeds: 2
task_set: validation
self_imitation: {n_updates: 256}
