"""One TRPO critic minibatch step, three ways, interleaved in this process (one thread):
autograd + ``optimizer.step()`` (sb3-contrib's), the hand-written MLP gradient +
``optimizer.step()`` (FastTRPO before), and the hand-written gradient written in place +
the direct fused Adam step (FastTRPO now). All on fused Adam, the presets' optimizer.

    python benchmarks/critic_step.py [--batch 128] [--steps 2000] [--rounds 3]
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch as th
from stable_baselines3.common.env_util import make_vec_env
from torch.nn import functional as F

import sb3_latent_bonus as slb
from sb3_latent_bonus.experiments.algorithms import FastTRPO, _DirectFusedAdam, _MLPCritic


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--batch", type=int, default=128)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    th.set_num_threads(1)
    venv = make_vec_env(slb.ENV_ID, n_envs=1, env_kwargs={"task_id": 2_000_000})
    policy = FastTRPO("MlpPolicy", venv, device="cpu", policy_kwargs={"optimizer_kwargs": {"fused": True}}).policy
    critic = _MLPCritic.of(policy)
    assert critic is not None  # MlpPolicy's critic
    optimizer = policy.optimizer
    obs, returns = th.randn(args.batch, *venv.observation_space.shape), th.randn(args.batch)  # type: ignore[misc]

    def autograd_step() -> None:
        loss = F.mse_loss(returns, policy.predict_values(obs).flatten())
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()

    def manual_step() -> None:
        for p in critic.parameters:
            p.grad = None  # FastTRPO before: a new gradient tensor per step
        critic.set_mse_grad(obs, returns)
        optimizer.step()

    optimizer.zero_grad()
    critic.allocate_grads()
    critic.set_mse_grad(obs, returns)
    optimizer.step()
    direct = _DirectFusedAdam.of(optimizer, critic.parameters)
    assert direct is not None

    def direct_step() -> None:
        critic.set_mse_grad(obs, returns)
        direct.step()

    ways = {"autograd + optimizer.step": autograd_step, "by hand + optimizer.step": manual_step}
    ways["by hand in place + direct fused Adam"] = direct_step
    seen: dict[str, list[float]] = {name: [] for name in ways}
    for _ in range(args.rounds):
        for name, step in ways.items():
            if name.startswith("by hand in place"):
                optimizer.zero_grad()
                critic.allocate_grads()
                direct = _DirectFusedAdam.of(optimizer, critic.parameters) or direct
            t0 = time.perf_counter()
            for _ in range(args.steps):
                step()
            seen[name].append((time.perf_counter() - t0) / args.steps * 1e6)
    base = statistics.median(seen["autograd + optimizer.step"])
    print(f"critic step, batch {args.batch}, median of {args.rounds} interleaved rounds of {args.steps} steps")
    for name, values in seen.items():
        us = statistics.median(values)
        print(f"{name:40s} {us:7.0f} us   {base / us:4.2f}x autograd's")


if __name__ == "__main__":
    main()
