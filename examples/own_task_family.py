"""The whole method on a task family of your own (not the pusher), with the public API only.

The family, written here: a point agent on the square [-1, 1]^2 must reach a hidden goal (the
task: its position depends on the task id and is not in the observation). The agent also
steers a *lever*, a second point that never matters for any reward; each step it moves either
itself or the lever (the third action entry chooses), so a bonus that rewards new lever
positions competes with the search for the goal. Observation: ``[agent x, y, lever x, y]``.

The path, as for any family:

1. train each prior task with SB3 (here PPO on a shaped reward) while ``RolloutLogger`` logs
   every state with the *sparse* task reward (``reward_key="sparse_reward"``) and the names
   of the state factors;
2. ``train_encoder`` on the logs: a multi-headed reward regression whose bottleneck is z;
3. look at what z encodes (``inspect_feature_map`` with the family's factors);
4. on a new task with the sparse reward only, wrap the VecEnv with
   ``VecLatentEntropyBonus(venv, encoder=...)`` and train with ``VAERetrainCallback``, next to
   the full-state bonus (``encoder=None``) and no bonus.

    python examples/own_task_family.py                  # about 10 minutes on 2 cores
    python examples/own_task_family.py --scale ci       # seconds: what CI runs
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env

import sb3_latent_bonus as slb
from sb3_latent_bonus.inspect_encoder import inspect_feature_map

FACTORS = {"agent": [0, 1], "lever": [2, 3]}
SCALES: dict[str, dict[str, int]] = {
    # prior tasks, PPO steps per prior task, encoder epochs, new tasks, seeds, steps per new-task run
    "ci": {"n_prior": 3, "prior_steps": 2048, "epochs": 2, "n_new": 1, "seeds": 1, "new_steps": 2048},
    "full": {"n_prior": 6, "prior_steps": 40_960, "epochs": 30, "n_new": 3, "seeds": 3, "new_steps": 61_440},
}


class LeverGoalEnv(gym.Env[np.ndarray, np.ndarray]):
    """Reach a hidden, task-dependent goal; a lever the agent can steer never matters.

    :param task_id: which goal (a point on the circle of radius 0.8, drawn from the id).
    :param shaped: reward the negative distance to the goal (for training prior tasks) instead
        of the sparse reward; ``info["sparse_reward"]`` always holds the sparse one.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012  (gymnasium declares it so)

    def __init__(self, task_id: int = 0, shaped: bool = False) -> None:
        angle = np.random.default_rng(task_id).uniform(0, 2 * np.pi)
        self.goal = 0.8 * np.array([np.cos(angle), np.sin(angle)])
        self.shaped = shaped
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.state = np.zeros(4)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.state = np.concatenate([np.zeros(2), self.np_random.uniform(-0.5, 0.5, 2)])
        return self.state.astype(np.float32), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        action = np.clip(action, -1.0, 1.0)
        moved = slice(2, 4) if action[2] > 0 else slice(0, 2)  # move the lever or the agent
        self.state[moved] = np.clip(self.state[moved] + 0.05 * action[:2], -1.0, 1.0)
        distance = float(np.linalg.norm(self.state[:2] - self.goal))
        sparse = float(distance < 0.1)
        reward = -distance if self.shaped else sparse
        return self.state.astype(np.float32), reward, False, False, {"sparse_reward": sparse}


def make_env(task_id: int, shaped: bool = False) -> gym.Env:
    return gym.wrappers.TimeLimit(LeverGoalEnv(task_id, shaped), max_episode_steps=80)


class FirstSuccess(BaseCallback):
    """The step of the first episode that reached the goal (task reward > 0)."""

    def __init__(self) -> None:
        super().__init__()
        self.step: int | None = None

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            episode = info.get("extrinsic_episode") or info.get("episode")
            if self.step is None and episode is not None and episode["r"] > 0:
                self.step = int(self.num_timesteps)
        return True


def train_prior_tasks(out: Path, n_prior: int, steps: int) -> Path:
    """Step 1: solve each prior task with PPO on the shaped reward, logging the sparse one."""
    for task_id in range(n_prior):
        path = out / "prior" / f"task_{task_id}"
        if (path / "manifest.json").exists():
            continue
        venv = make_vec_env(lambda t=task_id: make_env(t, shaped=True), n_envs=4, seed=task_id)
        logger = slb.RolloutLogger(path, task_id, reward_key="sparse_reward", factors=FACTORS)
        PPO("MlpPolicy", venv, n_steps=256, batch_size=256, seed=task_id, device="cpu").learn(steps, callback=logger)
    return out / "prior"


def run_new_task(method: str, task_id: int, seed: int, steps: int, encoder: str) -> int | None:
    """Step 4: one run on a new task with the sparse reward; the step of its first success."""
    venv: Any = make_vec_env(lambda: make_env(task_id), n_envs=4, seed=seed)
    callbacks: list[BaseCallback] = [first := FirstSuccess()]
    if method != "none":
        venv = slb.VecLatentEntropyBonus(venv, encoder=encoder if method == "latent" else None, beta=0.1)
        callbacks.append(slb.VAERetrainCallback())
    PPO("MlpPolicy", venv, n_steps=256, batch_size=256, seed=seed, device="cpu").learn(steps, callback=callbacks)
    return first.step


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scale", choices=sorted(SCALES), default="full", help="budget (default: full)")
    parser.add_argument("--out", default="runs/own-family", help="output folder (default: runs/own-family)")
    args = parser.parse_args(argv)
    scale, out = SCALES[args.scale], Path(args.out)
    torch.set_num_threads(1)
    t0 = time.perf_counter()

    prior = train_prior_tasks(out, scale["n_prior"], scale["prior_steps"])
    dataset = slb.PriorTaskDataset(prior, require_rewards=False)
    print(f"[1] prior logs: {dataset!r}")

    net, history = slb.train_encoder(dataset, latent_dim=2, hidden=(32, 32), epochs=scale["epochs"])
    encoder = str(net.save(out / "encoder.pt"))
    print(f"[2] encoder: {encoder} (best validation loss {min(history.val_loss):.4f})")

    states = np.concatenate([log.obs for log in dataset.tasks])
    report = inspect_feature_map(net.feature_map(), states, FACTORS, agent="agent")
    shares = {k: round(v, 3) for k, v in report.sensitivity_share.items()}
    print(f"[3] share of z's sensitivity per factor: {shares}")

    new_tasks = [1000 + k for k in range(scale["n_new"])]
    first: dict[str, list[int | None]] = {m: [] for m in ("latent", "full", "none")}
    for task_id in new_tasks:
        for seed in range(scale["seeds"]):
            for method in first:
                first[method].append(run_new_task(method, task_id, seed, scale["new_steps"], encoder))
    budget = scale["new_steps"]
    summary = {
        "scale": args.scale,
        "sensitivity_share": shares,
        "new_tasks": new_tasks,
        "seeds": scale["seeds"],
        "steps_per_run": budget,
        "first_success": first,
        "median_steps_to_first_success": {
            m: float(np.median([s if s is not None else budget for s in v])) for m, v in first.items()
        },
        "found_fraction": {m: float(np.mean([s is not None for s in v])) for m, v in first.items()},
        "seconds": time.perf_counter() - t0,
    }
    for m in first:
        print(
            f"[4] {m:6s} found the goal in {summary['found_fraction'][m]:.0%} of runs, median first success "
            f"{summary['median_steps_to_first_success'][m]:,.0f} steps (never = {budget:,})"
        )
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary


if __name__ == "__main__":
    main()
