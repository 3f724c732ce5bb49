"""Speed of the object-pusher environment and of SB3 training on it.

Prints env steps/s, the ratio of ``env.step`` time to the raw ``pymunk`` ``space.step`` time of
its substeps (same actions, same states, interleaved repeats in one process), and PPO / TRPO
training steps/s with 8 envs.

    python benchmarks/env_speed.py [--steps 20000] [--train-steps 16384] [--no-train]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np

import sb3_latent_bonus  # noqa: F401  (registers the env)
from sb3_latent_bonus.envs import ObjectPusherEnv


def _actions(n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, size=(n, 2)).astype(np.float32)


def time_env_step(env: ObjectPusherEnv, actions: np.ndarray, episode: int) -> float:
    """Seconds spent in ``env.step`` (resets excluded)."""
    env.reset(seed=0)
    total = 0.0
    step = env.step
    for i, a in enumerate(actions):
        if i % episode == 0:
            env.reset()
        t0 = time.perf_counter()
        step(a)
        total += time.perf_counter() - t0
    return total


def time_raw_physics(env: ObjectPusherEnv, actions: np.ndarray, episode: int) -> float:
    """Seconds spent in ``space.step`` alone for the same actions (pusher velocity set directly)."""
    env.reset(seed=0)
    total = 0.0
    speed, _dt, sub_dt, n = env.pusher_speed, env.dt, env.dt / env.substeps, env.substeps
    for i, a in enumerate(actions):
        if i % episode == 0:
            env.reset()
        space, pusher = env._space, env._pusher
        assert space is not None and pusher is not None
        pusher.velocity = (speed * float(a[0]), speed * float(a[1]))
        t0 = time.perf_counter()
        for _ in range(n):
            space.step(sub_dt)
        total += time.perf_counter() - t0
    return total


def env_ratio(steps: int, repeats: int = 7) -> dict[str, float]:
    """Interleave env and raw-physics repeats over the same actions; report the fastest repeat
    of each (the least disturbed by other processes) and the median of per-repeat ratios."""
    env = ObjectPusherEnv()
    wrapped = gym.make("sb3_latent_bonus/ObjectPusher-v0")
    actions = _actions(steps, 0)
    env_t, raw_t, wrapped_t = [], [], []
    for _ in range(repeats):
        env_t.append(time_env_step(env, actions, 100))
        raw_t.append(time_raw_physics(env, actions, 100))
        t0 = time.perf_counter()
        wrapped.reset(seed=0)
        for i, a in enumerate(actions):
            if i % 100 == 0:
                wrapped.reset()
            wrapped.step(a)
        wrapped_t.append(time.perf_counter() - t0)
    e, r, w = min(env_t), min(raw_t), min(wrapped_t)
    return {
        "env_steps_per_s": steps / e,
        "gym_make_steps_per_s_incl_resets": steps / w,
        "raw_physics_us_per_step": 1e6 * r / steps,
        "env_step_us": 1e6 * e / steps,
        "ratio_env_step_to_physics": e / r,
        "ratio_median_of_repeats": statistics.median(a / b for a, b in zip(env_t, raw_t, strict=False)),
    }


def train_speed(algo: str, steps: int) -> float:
    from sb3_contrib import TRPO
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    vec = make_vec_env("sb3_latent_bonus/ObjectPusher-v0", n_envs=8, seed=0)
    cls = {"PPO": PPO, "TRPO": TRPO}[algo]
    model = cls("MlpPolicy", vec, n_steps=256, seed=0, device="cpu")
    t0 = time.perf_counter()
    model.learn(steps)
    return steps / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=20000, help="env steps per timing repeat")
    parser.add_argument("--train-steps", type=int, default=16384, help="training steps per algorithm")
    parser.add_argument("--no-train", action="store_true", help="skip the PPO/TRPO timings")
    args = parser.parse_args()
    for key, value in env_ratio(args.steps).items():
        print(f"{key:36s} {value:10.2f}")
    if not args.no_train:
        import torch

        torch.set_num_threads(1)
        for algo in ("PPO", "TRPO"):
            print(f"{algo + ' train steps/s (8 envs)':36s} {train_speed(algo, args.train_steps):10.0f}")


if __name__ == "__main__":
    main()
