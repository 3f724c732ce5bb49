"""One PPO update of the ``paper-ppo`` preset (8 envs x 256 steps, minibatches of 256, 10 epochs,
fused Adam, ``LeanMlpPolicy``): SB3's ``PPO.train`` next to ``FastPPO`` with and without its
hand-written gradient, interleaved on one rollout each, median over rounds.

    python benchmarks/ppo_update.py [--rounds 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.logger import configure

from sb3_latent_bonus.envs.vector import make_pusher_vec_env
from sb3_latent_bonus.experiments.algorithms import FastPPO, LeanMlpPolicy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.distributions.Distribution.set_default_validate_args(False)
    models = {}
    for name, cls, kwargs in (
        ("SB3 PPO", PPO, {}),
        ("FastPPO, manual_grad=False", FastPPO, {"manual_grad": False}),
        ("FastPPO", FastPPO, {}),
    ):
        venv = make_pusher_vec_env(n_envs=8, seed=0, env_kwargs={"task_id": 2_000_000})
        model = cls(
            LeanMlpPolicy,
            venv,
            n_steps=256,
            batch_size=256,
            seed=0,
            device="cpu",
            policy_kwargs={"optimizer_kwargs": {"fused": True}},
            **kwargs,
        )
        model.set_logger(configure(None, []))
        model.learn(2048)  # one rollout (and one update); train() below reuses that rollout
        models[name] = model
    times: dict[str, list[float]] = {name: [] for name in models}
    for _ in range(args.rounds):
        for name, model in models.items():
            start = time.perf_counter()
            model.train()
            times[name].append(time.perf_counter() - start)
    for name, values in times.items():
        print(f"{name:28s} {1e3 * statistics.median(values):7.1f} ms per train() (80 minibatch steps)")


if __name__ == "__main__":
    main()
