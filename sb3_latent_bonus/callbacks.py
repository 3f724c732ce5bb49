"""SB3 callbacks: refit the VAE after every rollout (Algorithm 1), checkpoint the bonus, and
the action-entropy reward bonus of the paper's baselines."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecEnvWrapper

from sb3_latent_bonus.bonus import BonusModel
from sb3_latent_bonus.wrappers import LatentEntropyBonusWrapper, VecLatentEntropyBonus


def vec_bonus_wrappers(venv: VecEnv) -> list[VecLatentEntropyBonus]:
    """The :class:`VecLatentEntropyBonus` wrappers in ``venv``'s stack, outermost first."""
    found = []
    inner: Any = venv
    while isinstance(inner, VecEnvWrapper):
        if isinstance(inner, VecLatentEntropyBonus):
            found.append(inner)
        inner = inner.venv
    return found


def find_bonus_models(venv: VecEnv) -> list[BonusModel]:
    """The distinct bonus models of the bonus wrappers in ``venv``'s stack.

    Looks for :class:`VecLatentEntropyBonus` among the VecEnv wrappers, then for
    :class:`LatentEntropyBonusWrapper` inside the envs of a ``DummyVecEnv``.

    :raises ValueError: if there is none, or the gym wrapper lives in worker processes.
    """
    models: dict[int, BonusModel] = {id(w.bonus_model): w.bonus_model for w in vec_bonus_wrappers(venv)}
    inner: Any = venv
    while isinstance(inner, VecEnvWrapper):
        inner = inner.venv
    if isinstance(inner, DummyVecEnv):
        for env in inner.envs:
            e: Any = env
            while isinstance(e, gym.Wrapper):
                if isinstance(e, LatentEntropyBonusWrapper):
                    models.setdefault(id(e.bonus_model), e.bonus_model)
                e = e.env
    elif not models and any(venv.env_is_wrapped(LatentEntropyBonusWrapper)):
        raise ValueError(
            f"LatentEntropyBonusWrapper runs inside the worker processes of {type(inner).__name__}: each worker "
            "holds a copy of the bonus model that no callback can refit. Build the VecEnv without it and wrap "
            "it instead: VecLatentEntropyBonus(venv, encoder=..., beta=...)"
        )
    if not models:
        raise ValueError(
            "no bonus wrapper in the training env: wrap the env with LatentEntropyBonusWrapper or the VecEnv "
            "with VecLatentEntropyBonus (below any VecNormalize) before passing it to the algorithm"
        )
    return list(models.values())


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
    ``bonus/beta``, ``bonus/normalizer_std``, ``vae/loss``, ``vae/n_latents``, the task
    return ``bonus/extrinsic_ep_rew_mean`` and ``bonus/success_rate``. It also keeps
    ``rollout/ep_rew_mean`` the task return when a Monitor sits outside the bonus wrapper.

    :param verbose: 1 prints each refit.
    """

    def __init__(self, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.bonus_models: list[BonusModel] = []
        self.deferred: list[VecLatentEntropyBonus] = []

    def _init_callback(self) -> None:
        assert self.training_env is not None
        self.bonus_models = find_bonus_models(self.training_env)
        wrappers = vec_bonus_wrappers(self.training_env)
        buffer = getattr(self.model, "rollout_buffer", None)
        can_relabel = isinstance(self.model, OnPolicyAlgorithm) and hasattr(buffer, "compute_returns_and_advantage")
        for w in wrappers:
            if can_relabel:
                if w.defer_scoring():
                    self.deferred.append(w)
            elif w.scoring == "rollout":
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
        steps, n_envs = obs.shape[:2]
        if (steps, n_envs) != (buffer.buffer_size, buffer.n_envs):
            raise RuntimeError(
                f"VecLatentEntropyBonus recorded {steps} steps x {n_envs} envs but the rollout buffer holds "
                f"{buffer.buffer_size} x {buffer.n_envs}; was the env stepped outside collect_rollouts?"
            )
        weighted, _ = wrapper.bonus_model.bonus(obs.reshape(steps * n_envs, -1))
        buffer.rewards += weighted.reshape(steps, n_envs).astype(buffer.rewards.dtype)
        buffer.compute_returns_and_advantage(last_values=self.locals["values"], dones=self.locals["dones"])

    def _on_rollout_end(self) -> None:
        for w in self.deferred:
            self._relabel(w)
        for k, model in enumerate(self.bonus_models):
            prefix = "" if len(self.bonus_models) == 1 else f"{k}/"
            result = model.fit()
            for key, value in model.rollout_stats().items():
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
            assert self.training_env is not None
            models = find_bonus_models(self.training_env)
            for k, model in enumerate(models):
                suffix = "" if len(models) == 1 else f"_{k}"
                path = os.path.join(self.save_path, f"{self.name_prefix}_bonus{suffix}_{self.num_timesteps}_steps.pt")
                model.save(path)
                if self.verbose >= 2:
                    print(f"Saving bonus state to {path}")
        return super()._on_step()


class ActionEntropyBonusCallback(BaseCallback):
    """Adds ``beta * (-log pi(a|s))`` to each step's reward before SB3 stores it.

    The paper's action-entropy baseline for algorithms without an entropy term (TRPO), as in
    the first author's code; for PPO and A2C prefer ``ent_coef``. It edits the reward array of
    ``collect_rollouts`` in place in ``_on_step``, which SB3 calls before storing the step.

    :param beta: weight of the bonus, >= 0.
    """

    def __init__(self, beta: float = 0.01, verbose: int = 0) -> None:
        super().__init__(verbose)
        if not beta >= 0:
            raise ValueError(f"beta must be >= 0, got {beta}")
        self.beta = float(beta)
        self._sum = 0.0
        self._n = 0

    def _on_step(self) -> bool:
        log_probs = self.locals.get("log_probs")
        rewards = self.locals.get("rewards")
        if log_probs is None or rewards is None:
            raise ValueError("ActionEntropyBonusCallback needs an on-policy algorithm (PPO, A2C, TRPO)")
        bonus = -self.beta * (log_probs.detach().cpu().numpy() if isinstance(log_probs, torch.Tensor) else log_probs)
        rewards += np.asarray(bonus, dtype=rewards.dtype).reshape(rewards.shape)
        self._sum += float(np.sum(bonus))
        self._n += int(np.size(bonus))
        return True

    def _on_rollout_end(self) -> None:
        if self._n:
            self.logger.record("bonus/action_entropy_mean", self._sum / self._n)
        self._sum, self._n = 0.0, 0


def save_bonus_beside(model_path: str | Path, venv: VecEnv) -> list[Path]:
    """Save every bonus model of ``venv`` beside ``model_path`` (``model.zip`` -> ``model_bonus.pt``)."""
    base = Path(model_path)
    base = base.with_suffix("") if base.suffix == ".zip" else base
    models = find_bonus_models(venv)
    paths = []
    for k, m in enumerate(models):
        suffix = "" if len(models) == 1 else f"_{k}"
        paths.append(m.save(base.parent / f"{base.name}_bonus{suffix}.pt"))
    return paths
