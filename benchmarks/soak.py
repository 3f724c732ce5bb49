"""Soak test: memory of a long run with the bonus on an 8-env SubprocVecEnv.

PPO on the pusher with ``VecLatentEntropyBonus`` (the oracle feature map, or ``--encoder``'s z)
for ``--steps`` env steps; after every rollout it reads the resident set size (RSS) of the
main process and of every worker (``/proc``, Linux) and prints it every ``--every`` rollouts.
At the end it prints the growth of the total RSS after the warm-up (the first ``--warmup``
fraction of the steps): the goal is at most 50 MB over 1M steps.

    python benchmarks/soak.py [--steps 1000000] [--encoder runs/paper/encoder.pt] [--csv soak.csv]
    python benchmarks/soak.py --env-only [--steps 1000000] [--gc-every 128]

``--env-only`` steps the same 8 workers with uniform random actions and no learning, a few
minutes for 1M steps: the workers' memory alone (where the leak of issue 12 was).
``--gc-every`` sets the pusher's ``GC_EVERY_RESETS`` in the workers (0: never collect).
"""

from __future__ import annotations

import argparse
import csv
import os
import time
from pathlib import Path

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv

import sb3_latent_bonus as slb


def rss_mb(pid: int) -> float:
    """Resident set size of process ``pid`` in MB (0 if it is gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except (FileNotFoundError, ProcessLookupError):
        pass
    return 0.0


class Memory(BaseCallback):
    """Records (steps, seconds, main RSS, workers' RSS) after every rollout."""

    def __init__(self, pids: list[int], every: int) -> None:
        super().__init__()
        self.pids, self.every, self.rows = pids, every, []
        self.t0 = time.perf_counter()

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        self.record(self.num_timesteps)

    def record(self, steps: int) -> None:
        """Append (and every ``every`` rows print) the memory after ``steps`` env steps."""
        main, workers = rss_mb(os.getpid()), sum(rss_mb(p) for p in self.pids)
        self.rows.append((steps, time.perf_counter() - self.t0, main, workers))
        if len(self.rows) % self.every == 0:
            print(f"{steps:>9,d} steps  main {main:7.1f} MB  workers {workers:7.1f} MB", flush=True)


def make_pusher(task_id: int, gc_every: int | None) -> object:
    """The pusher as ``make_vec_env`` makes it, with the workers' ``GC_EVERY_RESETS`` set."""
    import gymnasium as gym

    import sb3_latent_bonus.envs.object_pusher as pusher

    if gc_every is not None:
        pusher.GC_EVERY_RESETS = gc_every if gc_every > 0 else 2**62
    return gym.make(slb.ENV_ID, task_id=task_id)


def env_only(venv: SubprocVecEnv, steps: int, memory: Memory) -> None:
    """Step ``venv`` with uniform random actions for ``steps`` env steps, recording memory
    every 2,048 steps as a rollout of 8 x 256 would."""
    import numpy as np

    rng = np.random.default_rng(0)
    venv.reset()
    for k in range(1, steps // venv.num_envs + 1):
        venv.step(rng.uniform(-1, 1, (venv.num_envs, 2)).astype(np.float32))
        if k % 256 == 0:
            memory.record(k * venv.num_envs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=1_000_000, help="env steps (default 1,000,000)")
    parser.add_argument("--encoder", default=None, help="saved encoder (default: the oracle slice o_0)")
    parser.add_argument("--warmup", type=float, default=0.1, help="fraction of steps before growth is measured")
    parser.add_argument("--every", type=int, default=20, help="print every this many rollouts (default 20)")
    parser.add_argument("--csv", default=None, help="write every rollout's row to this CSV")
    parser.add_argument("--env-only", action="store_true", help="step the workers with random actions, no PPO")
    parser.add_argument("--gc-every", type=int, default=None, help="the workers' GC_EVERY_RESETS (0: never)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    venv = make_vec_env(
        make_pusher,
        n_envs=8,
        seed=0,
        env_kwargs={"task_id": 1_000_000, "gc_every": args.gc_every},
        vec_env_cls=SubprocVecEnv,
    )
    pids = [p.pid for p in venv.processes]
    memory = Memory(pids, args.every)
    if args.env_only:
        try:
            env_only(venv, args.steps, memory)
        finally:
            venv.close()
    else:
        bonus = slb.VecLatentEntropyBonus(venv, encoder=args.encoder or slice(0, 2), beta=0.1)
        model = PPO("MlpPolicy", bonus, n_steps=256, batch_size=256, seed=0, device="cpu")
        try:
            model.learn(args.steps, callback=[slb.VAERetrainCallback(), memory])
        finally:
            bonus.close()
    rows = memory.rows
    start = next(r for r in rows if r[0] >= args.warmup * args.steps)
    end = rows[-1]
    growth = (end[2] + end[3]) - (start[2] + start[3])
    print(
        f"RSS after warm-up ({start[0]:,} steps): main {start[2]:.1f} MB + workers {start[3]:.1f} MB; "
        f"at the end ({end[0]:,} steps, {end[1]:.0f} s): main {end[2]:.1f} MB + workers {end[3]:.1f} MB; "
        f"growth {growth:+.1f} MB (goal: at most +50 MB)"
    )
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["steps", "seconds", "main_rss_mb", "workers_rss_mb"])
            writer.writerows(rows)


if __name__ == "__main__":
    main()
