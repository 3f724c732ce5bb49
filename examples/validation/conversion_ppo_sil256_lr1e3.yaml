# Issue 11's conversion study on validation tasks, with PPO, thirteenth round: a larger learning
# rate. In a PPO run that found the reward at 7,200 steps (latent, validation task 2,000,001,
# seed 0, the grid's setting) the bonus was off from 17k steps on, yet success stayed at 0.3-0.5
# to 163,840 steps: the policy's action std fell only from 0.99 to 0.80, each update moved the
# policy by an approximate KL of about 0.005 (TRPO's steps: about 0.015), and the trained
# policy's mean action never reached the goal (its sampled actions did in half the episodes).
# This asks whether PPO's steps are too small: learning_rate 1e-3 instead of SB3's 3e-4, the same
# for every method; otherwise conversion_ppo_sil256_seeds8.yaml.
#   mkdir -p runs/conv13/ppo_sil256_lr1e3 && cp docs/results/paper-trpo/encoder.pt runs/conv13/ppo_sil256_lr1e3/
#   sb3-latent-bonus benchmark --preset paper-ppo --config examples/validation/conversion_ppo_sil256_lr1e3.yaml --out runs/conv13/ppo_sil256_lr1e3 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 8
task_set: validation
self_imitation: {n_updates: 256}
algo_kwargs: {learning_rate: 0.001}
