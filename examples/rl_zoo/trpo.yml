# RL Zoo hyperparameters: TRPO (sb3-contrib) with the latent bonus on one new pusher task,
# with the per-run settings of the paper preset (8 envs x 256 steps; critic: 20 epochs of
# minibatch 128 at lr 1e-3; target_kl 0.02; beta 0.1; the bonus off once 10% of the last 100
# episodes succeed). The presets run FastTRPO, which takes the Fisher products on every 5th
# sample; RL Zoo runs sb3-contrib's TRPO on all of them. Train an encoder first
# (sb3-latent-bonus collect runs/prior && sb3-latent-bonus train-encoder runs/prior --out runs/encoder.pt), then:
#
#   python -m rl_zoo3.train --algo trpo --env sb3_latent_bonus/ObjectPusher-v0 \
#       --gym-packages sb3_latent_bonus --conf-file examples/rl_zoo/trpo.yml --eval-freq -1
#
# --eval-freq -1: RL Zoo would wrap its evaluation env in the same vec_env_wrapper, whose bonus
# no callback refits there. Docs: docs/modules/rl_zoo.md.
sb3_latent_bonus/ObjectPusher-v0:
  n_envs: 8
  n_timesteps: !!float 163840
  policy: MlpPolicy
  n_steps: 256
  batch_size: 128
  n_critic_updates: 20
  learning_rate: !!float 1e-3
  target_kl: 0.02
  env_kwargs:
    task_id: 1000000  # the first reported new task; prior tasks are 0-9
  vec_env_wrapper:
    - sb3_latent_bonus.VecLatentEntropyBonus:
        encoder: runs/encoder.pt
        beta: 0.1
        success_threshold: 0.1
  callback:
    - sb3_latent_bonus.VAERetrainCallback
