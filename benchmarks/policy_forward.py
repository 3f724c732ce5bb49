"""SB3's ``MlpPolicy`` (``ActorCriticPolicy``) against ``LeanMlpPolicy``, interleaved in this
process (one thread, distribution argument checks off as in ``run_one``): the forward pass a
rollout step makes (8 observations, no gradient) and ``evaluate_actions`` plus backward on a
PPO minibatch (256), the pusher's observation and action sizes.

    python benchmarks/policy_forward.py [--rounds 3]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy

from sb3_latent_bonus.experiments.algorithms import LeanMlpPolicy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    th.set_num_threads(1)
    th.distributions.Distribution.set_default_validate_args(False)
    obs_space = gym.spaces.Box(-np.inf, np.inf, (18,), np.float32)
    act_space = gym.spaces.Box(-1, 1, (2,), np.float32)
    sb3 = ActorCriticPolicy(obs_space, act_space, lambda _: 1e-3)
    lean = LeanMlpPolicy(obs_space, act_space, lambda _: 1e-3)
    lean.load_state_dict(sb3.state_dict())
    step_obs, batch_obs, batch_actions = th.randn(8, 18), th.randn(256, 18), th.randn(256, 2)

    def forward_us(policy: ActorCriticPolicy, n: int = 3000) -> float:
        t0 = time.perf_counter()
        with th.no_grad():
            for _ in range(n):
                policy(step_obs)
        return (time.perf_counter() - t0) / n * 1e6

    def evaluate_us(policy: ActorCriticPolicy, n: int = 1000) -> float:
        t0 = time.perf_counter()
        for _ in range(n):
            values, log_prob, entropy = policy.evaluate_actions(batch_obs, batch_actions)
            (values.sum() + log_prob.sum() + entropy.sum()).backward()  # type: ignore[union-attr]
        return (time.perf_counter() - t0) / n * 1e6

    seen: dict[str, list[float]] = {k: [] for k in ("fwd sb3", "fwd lean", "eval sb3", "eval lean")}
    for _ in range(args.rounds):
        seen["fwd sb3"].append(forward_us(sb3))
        seen["fwd lean"].append(forward_us(lean))
        seen["eval sb3"].append(evaluate_us(sb3))
        seen["eval lean"].append(evaluate_us(lean))
    m = {k: statistics.median(v) for k, v in seen.items()}
    print(f"median of {args.rounds} interleaved rounds (us per call)")
    print(f"forward, 8 observations:            MlpPolicy {m['fwd sb3']:6.0f}  LeanMlpPolicy {m['fwd lean']:6.0f}")
    print(f"evaluate_actions + backward, 256:   MlpPolicy {m['eval sb3']:6.0f}  LeanMlpPolicy {m['eval lean']:6.0f}")


if __name__ == "__main__":
    main()
