# The same PPO grid with the per-run settings before version 0.2: 8 DummyVecEnvs x 256 steps,
# SB3's PPO defaults (minibatch 64, 10 epochs).
#   sb3-latent-bonus benchmark --preset paper-ppo --config examples/validation/ppo_before.yaml --out runs/validation/ppo-before
methods: [latent, oracle]
n_new: 4
seeds: 3
task_set: validation
n_envs: 8
n_steps: 256
vec_env: dummy
algo_kwargs: {batch_size: 64}
