"""The object-pusher family: look at a task, split prior/new tasks, train PPO briefly.

python examples/pusher_env.py
"""

from __future__ import annotations

import gymnasium as gym
from PIL import Image
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

import sb3_latent_bonus
from sb3_latent_bonus import task_split


def main() -> None:
    split = task_split(n_prior=10, n_new=3)
    new_task = split.new[0]
    env = gym.make(sb3_latent_bonus.ENV_ID, task_id=new_task, render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    print(f"task {new_task}: o_0 at {obs[:2]}, goal at {obs[-2:]}, distance {info['distance']:.3f}")
    frame = env.render()
    assert frame is not None
    Image.fromarray(frame).save("pusher_task.png")
    print("first frame: pusher_task.png")

    vec_env = make_vec_env(sb3_latent_bonus.ENV_ID, n_envs=8, seed=0, env_kwargs={"task_id": new_task})
    model = PPO("MlpPolicy", vec_env, n_steps=256, seed=0, verbose=0).learn(20_000)
    mean, std = evaluate_policy(model, Monitor(env), n_eval_episodes=10)
    print(f"PPO after 20k steps without a bonus: return {mean:.2f} +- {std:.2f} (sparse reward: usually 0)")


if __name__ == "__main__":
    main()
