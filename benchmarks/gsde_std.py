"""The action std a fresh gSDE policy starts with on the pusher, for some ``log_std_init``: with
gSDE (``use_sde=True``) the noise is the policy's last hidden layer times drawn weights, so its
std depends on the layer's size and values as well as on ``log_std_init``. The std is the mean
over the states of random-action episodes (8 envs x 300 steps from seed 0) and over 3 policy
seeds; the same for the Gaussian policy the presets use (std 1.0 with SB3's ``log_std_init=0``).

    python benchmarks/gsde_std.py [--log-std-init 0 -1.27]
"""

from __future__ import annotations

import argparse

import numpy as np
import torch as th

from sb3_latent_bonus.envs.vector import make_pusher_vec_env
from sb3_latent_bonus.experiments.run import make_model


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--log-std-init", type=float, nargs="+", default=[0.0, -1.27])
    args = parser.parse_args()
    venv = make_pusher_vec_env(8, seed=0)
    rng = np.random.default_rng(0)
    seen = [venv.reset()]
    for _ in range(300):
        seen.append(venv.step(rng.uniform(-1, 1, (8, 2)).astype(np.float32))[0])
    obs = th.as_tensor(np.concatenate(seen), dtype=th.float32)

    def mean_std(algo_kwargs: dict) -> float:
        stds = []
        for seed in range(3):
            policy = make_model("trpo", venv, 256, seed, algo_kwargs).policy
            with th.no_grad():
                stds.append(policy.get_distribution(obs).distribution.stddev.mean().item())
        return float(np.mean(stds))

    print(f"{len(obs):,} states; Gaussian policy (the presets'): action std {mean_std({}):.3f}")
    for value in args.log_std_init:
        std = mean_std({"use_sde": True, "policy_kwargs": {"log_std_init": value}})
        print(f"gSDE, log_std_init {value:g}: action std {std:.3f}")


if __name__ == "__main__":
    main()
