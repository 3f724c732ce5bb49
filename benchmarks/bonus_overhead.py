"""Wall time of training with each bonus / without one, PPO and TRPO, 8 envs, the pusher.

Same steps, same seeds, default settings; the arms alternate in one process (plain, then each
bonus arm, repeated) and the fastest repeat of each is compared with plain's, with the median of
the per-repeat ratios beside it. Arms: ``oracle`` (the VAE over o_0), ``full`` (the VAE over the
full state), ``latent`` (the VAE over ``--encoder``'s z), ``rnd`` and ``re3`` (RND and RE3 over
the full state, :mod:`sb3_latent_bonus.novelty`). The breakdown times the bonus model's scoring
and its refit.

    python benchmarks/bonus_overhead.py [--steps 40960] [--repeats 3] [--algos PPO] \
        [--arms oracle,full,rnd,re3] [--encoder PATH]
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

#: arm -> (feature map, novelty model); the encoder arm's feature map is --encoder.
ARMS: dict[str, tuple[Any, str]] = {
    "oracle": (slice(0, 2), "vae"),
    "full": (None, "vae"),
    "latent": ("ENCODER", "vae"),
    "rnd": (None, "rnd"),
    "re3": (None, "re3"),
}
TIMES: dict[str, float] = defaultdict(float)


def _timed(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            TIMES[name] += time.perf_counter() - t0

    return wrapper


def run(algo: str, steps: int, arm: str | None, encoder: str | None) -> float:
    venv: Any = make_vec_env(slb.ENV_ID, n_envs=8, seed=0, env_kwargs={"task_id": 1_000_000})
    callback = None
    if arm is not None:
        feature, density = ARMS[arm]
        venv = slb.VecLatentEntropyBonus(venv, encoder=encoder if feature == "ENCODER" else feature, density=density)
        callback = slb.VAERetrainCallback()
    cls = {"PPO": PPO, "TRPO": TRPO}[algo]
    model = cls("MlpPolicy", venv, n_steps=256, seed=0, device="cpu")
    t0 = time.perf_counter()
    model.learn(steps, callback=callback)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=40960, help="training steps per run (default 40960)")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each arm (default 3)")
    parser.add_argument("--encoder", default=None, help="saved encoder (needed by the latent arm)")
    parser.add_argument("--algos", default="PPO,TRPO", help="comma-separated, from PPO,TRPO (default both)")
    parser.add_argument("--arms", default="oracle,full,rnd,re3", help="comma-separated, from " + ",".join(ARMS))
    args = parser.parse_args()
    arms = args.arms.split(",")
    unknown = [a for a in arms if a not in ARMS]
    if unknown:
        parser.error(f"--arms: unknown {unknown}; choose from {list(ARMS)}")
    if "latent" in arms and not args.encoder:
        parser.error("--arms latent needs --encoder PATH")
    torch.set_num_threads(1)
    BonusModel.bonus = _timed("scoring", BonusModel.bonus)  # type: ignore[method-assign]
    BonusModel.fit = _timed("refit", BonusModel.fit)  # type: ignore[method-assign]
    print(f"{args.steps} steps x 8 envs, {args.repeats} repeats, arms interleaved with plain")
    header = ("algo", "arm", "plain s", "arm s", "ratio", "median", "scoring", "refit")
    print("{:5s} {:7s} {:>8s} {:>8s} {:>6s} {:>6s} {:>8s} {:>7s}".format(*header))
    for algo in args.algos.split(","):
        plain: list[float] = []
        times: dict[str, list[float]] = defaultdict(list)
        parts: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
        for _ in range(args.repeats):
            plain.append(run(algo, args.steps, None, args.encoder))
            for arm in arms:
                TIMES.clear()
                times[arm].append(run(algo, args.steps, arm, args.encoder))
                for k, v in TIMES.items():
                    parts[arm][k] += v / args.repeats
        p = min(plain)
        for arm in arms:
            b = min(times[arm])
            ratios = [t / q for t, q in zip(times[arm], plain)]
            print(
                f"{algo:5s} {arm:7s} {p:8.2f} {b:8.2f} {b / p:6.3f} {statistics.median(ratios):6.3f} "
                f"{100 * parts[arm]['scoring'] / p:7.1f}% {100 * parts[arm]['refit'] / p:6.1f}%"
            )


if __name__ == "__main__":
    main()
