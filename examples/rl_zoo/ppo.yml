# RL Zoo hyperparameters: PPO with the latent bonus on one new pusher task, with the per-run
# settings of the paper-ppo preset (8 envs x 256 steps, minibatch 256, beta 0.1, the bonus off
# once 10% of the last 100 episodes succeed). Train an encoder first
# (sb3-latent-bonus collect runs/prior && sb3-latent-bonus train-encoder runs/prior --out runs/encoder.pt), then:
#
#   python -m rl_zoo3.train --algo ppo --env sb3_latent_bonus/ObjectPusher-v0 \
#       --gym-packages sb3_latent_bonus --conf-file examples/rl_zoo/ppo.yml --eval-freq -1
#
# --eval-freq -1: RL Zoo would wrap its evaluation env in the same vec_env_wrapper, whose bonus
# no callback refits there. Docs: docs/modules/rl_zoo.md.
sb3_latent_bonus/ObjectPusher-v0:
  n_envs: 8
  n_timesteps: !!float 163840
  policy: MlpPolicy
  n_steps: 256
  batch_size: 256
  env_kwargs:
    task_id: 1000000  # the first reported new task; prior tasks are 0-9
  vec_env_wrapper:
    - sb3_latent_bonus.VecLatentEntropyBonus:
        encoder: runs/encoder.pt
        beta: 0.1
        success_threshold: 0.1
  callback:
    - sb3_latent_bonus.VAERetrainCallback
