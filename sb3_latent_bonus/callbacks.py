"""SB3 callbacks: refit the VAE after every rollout (Algorithm 1), checkpoint the bonus, and
the action-entropy reward bonus of the paper's baselines."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback
from stable_baselines3.common.env_util import unwrap_wrapper
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, unwrap_vec_wrapper

from sb3_latent_bonus.bonus import BonusModel, BonusStats
from sb3_latent_bonus.features import map_batch
from sb3_latent_bonus.wrappers import LatentEntropyBonusWrapper, VecLatentEntropyBonus

BonusWrapper = LatentEntropyBonusWrapper | VecLatentEntropyBonus


def find_bonus_wrappers(venv: VecEnv) -> list[BonusWrapper]:
    """The bonus wrappers of ``venv``: its :class:`VecLatentEntropyBonus`, then the
    :class:`LatentEntropyBonusWrapper` inside each env of a ``DummyVecEnv``.

    :raises ValueError: if there is none, or the gym wrapper lives in worker processes.
    """
    found: list[BonusWrapper] = []
    vec = unwrap_vec_wrapper(venv, VecLatentEntropyBonus)
    if isinstance(vec, VecLatentEntropyBonus):
        found.append(vec)
    inner = venv.unwrapped
    if isinstance(inner, DummyVecEnv):
        for env in inner.envs:
            wrapper = unwrap_wrapper(env, LatentEntropyBonusWrapper)
            if isinstance(wrapper, LatentEntropyBonusWrapper):
                found.append(wrapper)
    elif not found and any(venv.env_is_wrapped(LatentEntropyBonusWrapper)):
        raise ValueError(
            f"LatentEntropyBonusWrapper runs inside the worker processes of {type(inner).__name__}: each worker "
            "holds a copy of the bonus model that no callback can refit. Build the VecEnv without it and wrap "
            "it instead: VecLatentEntropyBonus(venv, encoder=..., beta=...)"
        )
    if not found:
        raise ValueError(
            "no bonus wrapper in the training env: wrap the env with LatentEntropyBonusWrapper or the VecEnv "
            "with VecLatentEntropyBonus (below any VecNormalize) before passing it to the algorithm"
        )
    return found


def _by_model(wrappers: list[BonusWrapper]) -> list[tuple[BonusModel, list[BonusWrapper]]]:
    groups: dict[int, tuple[BonusModel, list[BonusWrapper]]] = {}
    for w in wrappers:
        groups.setdefault(id(w.bonus_model), (w.bonus_model, []))[1].append(w)
    return list(groups.values())


def _share(part: float, rest: float) -> float:
    """``part / (part + rest)``, 0 when both are 0."""
    total = float(part) + float(rest)
    return float(part) / total if total > 0 else 0.0


def find_bonus_models(venv: VecEnv) -> list[BonusModel]:
    """The distinct bonus models of the bonus wrappers of ``venv`` (see
    :func:`find_bonus_wrappers`)."""
    return [model for model, _ in _by_model(find_bonus_wrappers(venv))]


class VAERetrainCallback(BaseCallback):
    """Refits the bonus model's VAE on the latents of the rollout just collected.

    Algorithm 1 of the paper: the bonus of rollout k comes from the VAE fitted on rollout
    k-1. It finds the bonus wrappers through ``self.training_env`` and needs no arguments, so
    RL Zoo can build it from its hyperparameter file.

    With an on-policy algorithm it also takes over the scoring of
    :class:`~sb3_latent_bonus.wrappers.VecLatentEntropyBonus` (``scoring="auto"``): at the end of
    each rollout it scores all of the rollout's observations in one batch, adds the bonuses to
    the rollout buffer's rewards and recomputes returns and advantages, then refits.

    Each rollout it logs ``bonus/mean``, ``bonus/std``, ``bonus/raw_mean`` (``-ELBO``),
    ``bonus/beta``, ``bonus/on``, ``bonus/normalizer_std``, ``vae/loss``, ``vae/n_latents``,
    the task return ``bonus/extrinsic_ep_rew_mean`` and ``bonus/success_rate``; when it scores
    the rollout itself, also ``bonus/reward_share`` and ``bonus/advantage_share``: the bonus's
    share of the rollout's absolute rewards (against the rewards as SB3 stored them: task reward
    plus its time-limit bootstrap) and of its absolute advantages (the advantages with the bonus
    minus those without it, against those without it). It also keeps
    ``rollout/ep_rew_mean`` the task return when a Monitor sits outside the bonus wrapper.

    :param verbose: 1 prints each refit.
    """

    def __init__(self, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.groups: list[tuple[BonusModel, list[BonusWrapper]]] = []
        self.deferred: list[VecLatentEntropyBonus] = []
        self._shares: dict[int, dict[str, float]] = {}

    @property
    def bonus_models(self) -> list[BonusModel]:
        """The bonus models this callback refits."""
        return [model for model, _ in self.groups]

    def _init_callback(self) -> None:
        if self.training_env is None:
            raise ValueError("VAERetrainCallback needs a model with a training env")
        if not isinstance(self.model, OnPolicyAlgorithm):
            raise ValueError(
                f"VAERetrainCallback supports on-policy algorithms (PPO, A2C, TRPO), got {type(self.model).__name__}: "
                "an off-policy algorithm ends a 'rollout' every train_freq steps, so the VAE would be refit on a "
                "handful of latents and a beta schedule would run out within a few hundred steps"
            )
        wrappers = find_bonus_wrappers(self.training_env)
        self.groups = _by_model(wrappers)
        for model, _ in self.groups:
            model.refit_attached = True
        buffer = getattr(self.model, "rollout_buffer", None)
        can_relabel = isinstance(self.model, OnPolicyAlgorithm) and hasattr(buffer, "compute_returns_and_advantage")
        for wrapper in wrappers:
            if not isinstance(wrapper, VecLatentEntropyBonus):
                continue
            if can_relabel:
                if wrapper.defer_scoring():
                    self.deferred.append(wrapper)
            elif wrapper.scoring == "rollout":
                raise ValueError(
                    f"VecLatentEntropyBonus(scoring='rollout') needs an on-policy algorithm with a rollout buffer, "
                    f"got {type(self.model).__name__}; use scoring='step' or 'auto'"
                )

    def _on_rollout_start(self) -> None:
        for w in self.deferred:
            w.pop_rollout_observations()  # drop what an interrupted rollout left

    def _on_step(self) -> bool:
        # Runs before SB3 reads info["episode"]: an outer Monitor counted the bonus too.
        for info in self.locals.get("infos", ()):
            extrinsic = info.get("extrinsic_episode")
            if extrinsic is not None and "episode" in info:
                info["episode"]["r"] = extrinsic["r"]
        return True

    def _relabel(self, wrapper: VecLatentEntropyBonus) -> None:
        obs = wrapper.pop_rollout_observations()
        buffer = self.model.rollout_buffer  # type: ignore[attr-defined]
        steps, n_envs = next(iter(obs.values())).shape[:2] if isinstance(obs, dict) else obs.shape[:2]
        if (steps, n_envs) != (buffer.buffer_size, buffer.n_envs):
            raise RuntimeError(
                f"VecLatentEntropyBonus recorded {steps} steps x {n_envs} envs but the rollout buffer holds "
                f"{buffer.buffer_size} x {buffer.n_envs}; was the env stepped outside collect_rollouts?"
            )
        weighted = wrapper.bonus_model.bonus(map_batch(lambda a: a.reshape(steps * n_envs, *a.shape[2:]), obs))
        bonus = weighted.reshape(steps, n_envs).astype(buffer.rewards.dtype)
        task_rewards, task_advantages = np.abs(buffer.rewards).sum(), buffer.advantages.copy()
        buffer.rewards += bonus
        buffer.compute_returns_and_advantage(last_values=self.locals["values"], dones=self.locals["dones"])
        # How much of what the policy is pushed by comes from the bonus (1: all, 0: none).
        self._shares[id(wrapper.bonus_model)] = {
            "bonus/reward_share": _share(np.abs(bonus).sum(), task_rewards),
            "bonus/advantage_share": _share(
                np.abs(buffer.advantages - task_advantages).sum(), np.abs(task_advantages).sum()
            ),
        }

    def _on_rollout_end(self) -> None:
        for w in self.deferred:
            self._relabel(w)
        for k, (model, wrappers) in enumerate(self.groups):
            prefix = "" if len(self.groups) == 1 else f"{k}/"
            result = model.fit()
            values = {**model.pop_stats(), **self._shares.pop(id(model), {})}
            for wrapper in wrappers:
                values.update(wrapper.episodes.pop_stats())
            for key, value in values.items():
                self.logger.record(key.replace("/", f"/{prefix}", 1), value)
            if result is not None:
                self.logger.record(f"vae/{prefix}loss", result.loss)
                self.logger.record(f"vae/{prefix}n_latents", result.n_latents)
                if self.verbose:
                    print(f"VAE refit {result.iteration}: loss {result.loss:.3f} on {result.n_latents} latents")


class BonusCheckpointCallback(CheckpointCallback):
    """SB3's ``CheckpointCallback`` that also saves the bonus state beside each model file.

    Writes ``{name_prefix}_{steps}_steps.zip`` and ``{name_prefix}_bonus_{steps}_steps.pt``
    (one bonus file per bonus model, numbered if there are several). Resume with
    ``PPO.load(...)`` and :meth:`VecLatentEntropyBonus.load` (or
    ``LatentEntropyBonusWrapper(env, bonus_model=BonusModel.load(...))``).
    """

    def _on_step(self) -> bool:
        if self.n_calls % self.save_freq == 0:
            assert self.training_env is not None  # set by BaseCallback.init_callback
            wrappers = [ws[0] for _, ws in _by_model(find_bonus_wrappers(self.training_env))]
            for k, wrapper in enumerate(wrappers):
                suffix = "" if len(wrappers) == 1 else f"_{k}"
                path = os.path.join(self.save_path, f"{self.name_prefix}_bonus{suffix}_{self.num_timesteps}_steps.pt")
                wrapper.save_bonus(path)
                if self.verbose >= 2:
                    print(f"Saving bonus state to {path}")
        return super()._on_step()


class ActionEntropyBonusCallback(BaseCallback):
    """Adds ``beta * (-log pi(a|s))`` to each step's reward before SB3 stores it.

    The paper's action-entropy baseline, the same reward bonus for every on-policy algorithm
    (PPO, A2C, TRPO), as in the first author's code. (PPO's ``ent_coef`` is another thing: a
    loss term, not a reward, and TRPO has none.) It edits the reward array of
    ``collect_rollouts`` in place in ``_on_step``, which SB3 calls before storing the step, so
    the bonus takes part in GAE like the state bonuses. Logs ``bonus/mean``, ``bonus/std``
    and ``bonus/beta`` each rollout, like :class:`VAERetrainCallback`.

    :param beta: weight of the bonus, >= 0.
    """

    def __init__(self, beta: float = 0.01, verbose: int = 0) -> None:
        super().__init__(verbose)
        if not (isinstance(beta, (int, float)) and beta >= 0):
            raise ValueError(f"beta must be a number >= 0, got {beta!r}")
        self.beta = float(beta)
        self.stats = BonusStats()

    def _on_step(self) -> bool:
        log_probs = self.locals.get("log_probs")
        rewards = self.locals.get("rewards")
        if log_probs is None or rewards is None:
            raise ValueError(
                "ActionEntropyBonusCallback needs an on-policy algorithm (PPO, A2C, TRPO), "
                f"got {type(self.model).__name__}"
            )
        neg_log_pi = -(log_probs.detach().cpu().numpy() if isinstance(log_probs, torch.Tensor) else log_probs)
        bonus = self.beta * np.asarray(neg_log_pi, dtype=np.float64).reshape(rewards.shape)
        rewards += bonus.astype(rewards.dtype)
        self.stats.add(bonus.ravel(), neg_log_pi.ravel())
        return True

    def _on_rollout_end(self) -> None:
        self.logger.record("bonus/beta", self.beta)
        for key, value in self.stats.pop().items():
            self.logger.record(key, value)


def save_bonus_beside(model_path: str | Path, venv: VecEnv) -> list[Path]:
    """Save every bonus model of ``venv`` beside ``model_path`` (``model.zip`` -> ``model_bonus.pt``)."""
    base = Path(model_path)
    base = base.with_suffix("") if base.suffix == ".zip" else base
    wrappers = [ws[0] for _, ws in _by_model(find_bonus_wrappers(venv))]
    paths = []
    for k, w in enumerate(wrappers):
        suffix = "" if len(wrappers) == 1 else f"_{k}"
        paths.append(w.save_bonus(base.parent / f"{base.name}_bonus{suffix}.pt"))
    return paths
