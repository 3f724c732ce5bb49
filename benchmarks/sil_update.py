"""What :meth:`~sb3_latent_bonus.callbacks.SelfImitationCallback.update` costs with the
``paper-ppo`` preset's policy (:class:`~sb3_latent_bonus.experiments.algorithms.FastPPO` with
:class:`~sb3_latent_bonus.experiments.algorithms.LeanMlpPolicy`), on a buffer of the pusher's
observations, as the runs take it (the policy's hand-written step gradient,
``LeanMlpPolicy.imitation_grad_``, and torch's fused Adam,
:data:`~sb3_latent_bonus.experiments.run.SELF_IMITATION_DEFAULTS`), against the ways 0.4 took
the same steps before, interleaved ``--rounds`` times:

- the hand-written gradient with the callback's default per-tensor Adam;
- autograd (the hook declined) with that Adam; the same steps as the hand-written gradient to
  float rounding (tested in tests/test_experiments_algorithms.py), as fused Adam is to the
  per-tensor one (tests/test_callbacks.py);
- autograd with each minibatch stacked from its own rows and the gradients cleared by
  ``policy.zero_grad`` (0.4's first; the same steps bit for bit, tested in
  tests/test_callbacks.py).

    python benchmarks/sil_update.py [--transitions 20000] [--n-updates 256] [--batch-size 256] [--rounds 5]

The figures are the median seconds per update of each and their ratios to the first.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch
from stable_baselines3.common.logger import configure

from sb3_latent_bonus.callbacks import SelfImitationCallback
from sb3_latent_bonus.envs.vector import PusherVecEnv
from sb3_latent_bonus.experiments.algorithms import FastPPO, LeanMlpPolicy
from sb3_latent_bonus.experiments.run import POLICY_DEFAULTS, SELF_IMITATION_DEFAULTS


def _stacking_update(sil: SelfImitationCallback, model: FastPPO) -> float:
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
    model = FastPPO(
        LeanMlpPolicy, env, n_steps=256, batch_size=256, seed=0, device="cpu", policy_kwargs=dict(POLICY_DEFAULTS)
    )
    model.set_logger(configure(None, []))
    rng = np.random.default_rng(0)
    low, high = env.action_space.low, env.action_space.high
    obs_dim = env.observation_space.shape[0]
    observations = [rng.standard_normal(obs_dim).astype(np.float32) for _ in range(args.transitions)]
    actions = [rng.uniform(low, high).astype(np.float32) for _ in range(args.transitions)]

    def callback(**kwargs: object) -> SelfImitationCallback:
        """A callback on the model with the stored transitions (its own Adam: timing only)."""
        sil = SelfImitationCallback(n_updates=args.n_updates, batch_size=args.batch_size, seed=0, **kwargs)  # type: ignore[arg-type]
        sil.init_callback(model)
        sil.observations, sil.actions = list(observations), list(actions)
        return sil

    fused, plain = callback(**SELF_IMITATION_DEFAULTS), callback()

    def autograd_update() -> float | None:
        model.policy.imitation_grad_ = _decline  # type: ignore[method-assign]
        try:
            return plain.update()
        finally:
            del model.policy.imitation_grad_

    variants = {
        "update(), as the runs take it (hand-written gradient, fused Adam)": fused.update,
        "hand-written gradient, per-tensor Adam": plain.update,
        "autograd, per-tensor Adam (before)": autograd_update,
        "autograd, stacked per minibatch (0.4's first)": lambda: _stacking_update(plain, model),
    }
    times: dict[str, list[float]] = {name: [] for name in variants}
    for _ in range(args.rounds):
        for name, fn in variants.items():
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    medians = {k: statistics.median(v) for k, v in times.items()}
    print(
        f"{args.transitions} stored transitions, {args.n_updates} steps of {args.batch_size} per update, "
        f"{args.rounds} rounds"
    )
    base = next(iter(medians.values()))
    for name, m in medians.items():
        print(f"  {name}: {m:.3f} s per update ({m / base:.2f}x)")


def _decline(*args: object) -> None:
    """An ``imitation_grad_`` that leaves every step to autograd."""
    return None


if __name__ == "__main__":
    main()
