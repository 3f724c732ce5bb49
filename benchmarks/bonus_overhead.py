"""Wall time of training with the latent bonus / without it, PPO and TRPO, 8 envs, the pusher.

Same steps, same seeds, default settings; plain and bonus runs alternate in one process and the
fastest repeat of each is compared. The breakdown times the bonus model's scoring (``bonus``),
its refit (``fit``) and the wrapper's own bookkeeping.

    python benchmarks/bonus_overhead.py [--steps 40960] [--repeats 3] [--encoder PATH]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

import torch
from sb3_contrib import TRPO
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

import sb3_latent_bonus as slb
from sb3_latent_bonus.bonus import BonusModel

TIMES: dict[str, float] = defaultdict(float)


def _timed(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            TIMES[name] += time.perf_counter() - t0

    return wrapper


def run(algo: str, steps: int, bonus: bool, encoder: Any) -> float:
    venv: Any = make_vec_env(slb.ENV_ID, n_envs=8, seed=0, env_kwargs={"task_id": 1_000_000})
    callback = None
    if bonus:
        venv = slb.VecLatentEntropyBonus(venv, encoder=encoder, beta=0.1)
        callback = slb.VAERetrainCallback()
    cls = {"PPO": PPO, "TRPO": TRPO}[algo]
    model = cls("MlpPolicy", venv, n_steps=256, seed=0, device="cpu")
    t0 = time.perf_counter()
    model.learn(steps, callback=callback)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=40960, help="training steps per run (default 40960)")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each variant (default 3)")
    parser.add_argument("--encoder", default=None, help="saved encoder; default: the oracle slice o_0")
    parser.add_argument("--algos", default="PPO,TRPO", help="comma-separated, from PPO,TRPO (default both)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    encoder: Any = args.encoder or slice(0, 2)
    BonusModel.bonus = _timed("scoring", BonusModel.bonus)  # type: ignore[method-assign]
    BonusModel.fit = _timed("refit", BonusModel.fit)  # type: ignore[method-assign]
    print(
        f"feature map: {'encoder ' + args.encoder if args.encoder else 'oracle slice o_0'}; {args.steps} steps x 8 envs"
    )
    print(f"{'algo':5s} {'plain s':>8s} {'bonus s':>8s} {'ratio':>6s} {'median':>6s} {'scoring':>8s} {'refit':>7s}")
    for algo in args.algos.split(","):
        plain, with_bonus, ratios = [], [], []
        TIMES.clear()
        for _ in range(args.repeats):
            plain.append(run(algo, args.steps, False, encoder))
            with_bonus.append(run(algo, args.steps, True, encoder))
            ratios.append(with_bonus[-1] / plain[-1])
        p, b = min(plain), min(with_bonus)
        per_run = {k: v / args.repeats for k, v in TIMES.items()}
        print(
            f"{algo:5s} {p:8.2f} {b:8.2f} {b / p:6.3f} {statistics.median(ratios):6.3f} "
            f"{100 * per_run.get('scoring', 0) / p:7.1f}% {100 * per_run.get('refit', 0) / p:6.1f}%"
        )


if __name__ == "__main__":
    main()
