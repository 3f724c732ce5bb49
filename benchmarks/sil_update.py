"""What stacking the stored transitions once per update saves
:meth:`~sb3_latent_bonus.callbacks.SelfImitationCallback.update` (it does so where its
minibatches take at least half as many rows as are stored): its time against the same steps
with each minibatch stacked from its own rows and the gradients cleared by
``policy.zero_grad`` (how 0.4 took them before), on a buffer of the pusher's observations and
the ``paper-ppo`` preset's policy, interleaved ``--rounds`` times.

    python benchmarks/sil_update.py [--transitions 20000] [--n-updates 256] [--batch-size 256] [--rounds 5]

The two give the same losses and weights bit for bit (tested in tests/test_callbacks.py), so
only the time differs. The figure is the median seconds per update of each and their ratio.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.logger import configure

from sb3_latent_bonus.callbacks import SelfImitationCallback
from sb3_latent_bonus.envs.vector import PusherVecEnv


def _stacking_update(sil: SelfImitationCallback, model: PPO) -> float:
    """The update with each minibatch stacked from its own stored rows."""
    policy, optimizer = model.policy, sil._optimizer
    assert optimizer is not None
    losses = []
    policy.set_training_mode(True)
    for _ in range(sil.n_updates):
        n = len(sil.actions)
        rows = sil._rng.choice(n, size=min(sil.batch_size, n), replace=False)
        obs = torch.as_tensor(np.stack([sil.observations[j] for j in rows]))
        actions = torch.as_tensor(np.stack([sil.actions[j] for j in rows]))
        loss = torch.clamp(-policy.get_distribution(obs).log_prob(actions), max=sil.max_nlogp).mean()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        policy.zero_grad(set_to_none=True)
        losses.append(float(loss.detach()))
    policy.set_training_mode(False)
    return float(np.mean(losses))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--transitions", type=int, default=20_000, help="stored transitions")
    parser.add_argument("--n-updates", type=int, default=256, help="steps per update (the PPO grid's)")
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(1)
    env = PusherVecEnv(n_envs=8, env_kwargs={"task_id": 2_000_000})
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=256, seed=0, device="cpu")
    model.set_logger(configure(None, []))
    sil = SelfImitationCallback(n_updates=args.n_updates, batch_size=args.batch_size, seed=0)
    sil.init_callback(model)
    rng = np.random.default_rng(0)
    low, high = env.action_space.low, env.action_space.high
    obs_dim = env.observation_space.shape[0]
    for _ in range(args.transitions):
        sil.observations.append(rng.standard_normal(obs_dim).astype(np.float32))
        sil.actions.append(rng.uniform(low, high).astype(np.float32))
    times: dict[str, list[float]] = {"update()": [], "stacked per minibatch": []}
    for _ in range(args.rounds):
        for name, fn in (
            ("update()", sil.update),
            ("stacked per minibatch", lambda: _stacking_update(sil, model)),
        ):
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    medians = {k: statistics.median(v) for k, v in times.items()}
    print(
        f"{args.transitions} stored transitions, {args.n_updates} steps of {args.batch_size} per update, "
        f"{args.rounds} rounds"
    )
    for name, m in medians.items():
        print(f"  {name}: {m:.3f} s per update")
    print(f"ratio: {medians['stacked per minibatch'] / medians['update()']:.2f}x")


if __name__ == "__main__":
    main()
