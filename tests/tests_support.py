"""Helpers shared by several test modules (importable because ``tests`` is on pythonpath)."""

from __future__ import annotations

from pathlib import Path


def blas_threads() -> list[int]:
    """The thread count of every BLAS library loaded in this process (threadpoolctl)."""
    from threadpoolctl import threadpool_info

    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


def tiny_pusher_encoder(root: Path, steps: int = 600) -> Path:
    """A pusher encoder trained for a few steps on two scripted prior tasks (seconds)."""
    from sb3_latent_bonus import PriorTaskDataset, train_encoder
    from sb3_latent_bonus.envs.collect import collect_prior_tasks

    collect_prior_tasks(root / "prior", [0, 1], steps, method="scripted", n_jobs=1)
    net, _ = train_encoder(PriorTaskDataset(root / "prior"), hidden=(16,), epochs=1, steps_per_epoch=3)
    return net.save(root / "encoder.pt")


def log_counter_env(path: Path, vec_normalize: bool, **logger_kwargs: object) -> None:
    """Log 30 steps of PPO on 3 ``CounterEnv`` (optionally under VecNormalize) to ``path``
    (task 7, chunks of 7 steps)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize
    from toy_envs import CounterEnv

    from sb3_latent_bonus.data import RolloutLogger

    venv = make_vec_env(CounterEnv, n_envs=3)
    if vec_normalize:
        venv = VecNormalize(venv)
    algo = PPO("MlpPolicy", venv, n_steps=10, batch_size=30, n_epochs=1, seed=0, device="cpu")
    algo.learn(30, callback=RolloutLogger(path, task_id=7, chunk_size=7, **logger_kwargs))  # type: ignore[arg-type]
