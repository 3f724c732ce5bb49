# The same grid with the per-run settings of every preset before version 0.2: 8 DummyVecEnvs
# x 256 steps, TRPO's critic in minibatches of 128, Fisher-vector products on the whole batch
# (FastTRPO with fisher_subsample=1 is sb3-contrib's TRPO update), on the DummyVecEnv they ran on.
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/trpo_before.yaml --out runs/validation/trpo-before
methods: [latent, oracle]
n_new: 4
seeds: 3
task_set: validation
n_envs: 8
n_steps: 256
vec_env: dummy
algo_kwargs: {batch_size: 128, fisher_subsample: 1}
