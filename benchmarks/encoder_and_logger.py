"""Encoder training time (10 tasks x 100k states, 2 cores) and the RolloutLogger's cost on PPO.

    python benchmarks/encoder_and_logger.py [--data DIR] [--steps 40960] [--repeats 3]

Without ``--data`` it first collects 10 x 100k scripted states into a temporary folder.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

import sb3_latent_bonus as slb
from sb3_latent_bonus.data import PriorTaskDataset, RolloutLogger
from sb3_latent_bonus.encoder import input_indices_from_spec, train_encoder
from sb3_latent_bonus.envs.collect import collect_prior_tasks


def ppo_run(steps: int, log_dir: Path | None) -> float:
    venv = make_vec_env(slb.ENV_ID, n_envs=8, seed=0, env_kwargs={"task_id": 0})
    model = PPO("MlpPolicy", venv, n_steps=256, seed=0, device="cpu")
    callback = RolloutLogger(log_dir, task_id=0) if log_dir is not None else None
    t0 = time.perf_counter()
    model.learn(steps, callback=callback)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", default=None, help="a prior-task dataset of 10 x 100k states")
    parser.add_argument("--steps", type=int, default=40960, help="PPO steps per logger timing run")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--logger-only", action="store_true", help="skip the encoder timing")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        if not args.logger_only:
            time_encoder(args.data, Path(tmp))
        time_logger(args.steps, args.repeats, Path(tmp))


def time_encoder(data: str | None, tmp: Path) -> None:
    """Collect (unless ``data``) and train the encoder on 10 x 100k states; print the time."""
    if data is None:
        data = str(tmp / "prior")
        t0 = time.perf_counter()
        collect_prior_tasks(data, slb.task_split(10, 0).prior, 100_000, method="scripted", n_jobs=2)
        print(f"collected 10 x 100k scripted states in {time.perf_counter() - t0:.1f} s")
    dataset = PriorTaskDataset(data)
    print(dataset)
    torch.set_num_threads(2)
    t0 = time.perf_counter()
    _, history = train_encoder(
        dataset, input_indices=input_indices_from_spec("no-goal", dataset.obs_shape[0], dataset.factors)
    )
    print(
        f"encoder training: {time.perf_counter() - t0:.1f} s wall (2 torch threads), "
        f"{len(history.train_loss)} epochs, best {history.best_epoch + 1}, val loss {min(history.val_loss):.5f}"
    )


def time_logger(steps: int, repeats: int, tmp: Path) -> None:
    """PPO with and without RolloutLogger, alternating; print the ratio."""
    torch.set_num_threads(1)
    plain, logged = [], []
    for r in range(repeats):
        plain.append(ppo_run(steps, None))
        logged.append(ppo_run(steps, tmp / f"log_{r}"))
    ratio = min(logged) / min(plain)
    median = statistics.median(a / b for a, b in zip(logged, plain))
    print(
        f"RolloutLogger on PPO (8 envs, {steps} steps): {min(plain):.2f} s plain, {min(logged):.2f} s logged, "
        f"ratio {ratio:.3f} (median of repeats {median:.3f})"
    )


if __name__ == "__main__":
    main()
