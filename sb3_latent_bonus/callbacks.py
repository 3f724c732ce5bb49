"""SB3 callbacks: refit the VAE after every rollout (Algorithm 1), checkpoint the bonus, the
action-entropy reward bonus of the paper's baselines, self-imitation of successful episodes,
a rollout length and algorithm settings that change once episodes succeed, and a cap on the
action std."""

from __future__ import annotations

import math
import operator
import os
from pathlib import Path
from typing import Any, cast

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback
from stable_baselines3.common.env_util import unwrap_wrapper
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, unwrap_vec_wrapper

from sb3_latent_bonus.bonus import BonusModel, BonusStats
from sb3_latent_bonus.features import map_batch, stack_batches
from sb3_latent_bonus.numpy_nn import single_blas_thread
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
    ``bonus/beta``, ``bonus/on``, ``bonus/normalizer_std``, ``vae/loss`` (the novelty model's
    fit loss; not logged for RE3, which learns nothing), ``vae/n_latents``,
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
        # The rollout's scoring and the refit are the bonus's large matrix products: one BLAS
        # thread (the same results; see single_blas_thread).
        with single_blas_thread():
            self._score_and_refit()

    def _score_and_refit(self) -> None:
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
                if not math.isnan(result.loss):  # a model that learns nothing (RE3) returns nan: no loss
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
    the bonus takes part in GAE like the state bonuses. Like the bonus wrappers it writes the
    reward before the bonus to ``info["extrinsic_reward"]`` (where no wrapper did), which
    :class:`SelfImitationCallback` reads. Logs ``bonus/mean``, ``bonus/std`` and
    ``bonus/beta`` each rollout, like :class:`VAERetrainCallback`.

    A Gaussian policy on a bounded action box whose actions are clipped (SB3's default) can
    raise ``-log pi(a|s)`` without bound by widening its std: the clipped actions the env sees
    change no more once most fall outside the box, and the bonus grows with ``log std``.
    ``bounded=True`` takes the density of the action squashed into the box instead, as SAC's
    tanh policies do: with the box's centre ``c`` and half-width ``h``, the bonus is
    ``beta * (-log pi(a|s) + sum_i log(1 - tanh((a_i - c_i) / h_i)^2))``, the negative log
    density of ``c + h * tanh((a - c) / h)`` (a squashed action the bonus measures, not the
    clipped one the env gets). Its expectation, that squashed action's entropy, is at most the
    log volume of the box, so a std far beyond the box lowers it; each step's value has no lower
    bound (about ``-2 beta sum_i |a_i - c_i| / h_i`` far outside the box), so it also costs a
    policy whose mean action lies outside the box.

    :param beta: weight of the bonus, >= 0.
    :param bounded: the density of the action squashed into the box (a ``Box`` action space
        with finite bounds and a policy that clips its actions, not one with
        ``squash_output=True``, whose ``log_prob`` already is the squashed action's); ``False``
        (default, the paper's baseline): the Gaussian's own.
    """

    def __init__(self, beta: float = 0.01, bounded: bool = False, verbose: int = 0) -> None:
        super().__init__(verbose)
        if not (isinstance(beta, (int, float)) and beta >= 0):
            raise ValueError(f"beta must be a number >= 0, got {beta!r}")
        if not isinstance(bounded, bool):
            raise ValueError(f"bounded must be True or False, got {bounded!r}")
        self.beta = float(beta)
        self.bounded = bounded
        self.stats = BonusStats()
        self._centre: np.ndarray | None = None
        self._half_width: np.ndarray | None = None

    def _init_callback(self) -> None:
        if not self.bounded:
            return
        space = self.model.action_space
        if not isinstance(space, spaces.Box) or not (np.isfinite(space.low).all() and np.isfinite(space.high).all()):
            raise ValueError(f"bounded=True needs a Box action space with finite bounds, got {space}")
        if getattr(self.model.policy, "squash_output", False):
            raise ValueError(
                "bounded=True is for policies that clip their actions; this one squashes them "
                "(squash_output=True) and its log_prob already is the squashed action's: use bounded=False"
            )
        low, high = space.low.astype(np.float64).ravel(), space.high.astype(np.float64).ravel()
        if not np.all(high > low):
            raise ValueError(f"bounded=True needs every action dimension to have high > low, got {space}")
        self._centre, self._half_width = (high + low) / 2, (high - low) / 2

    def _on_step(self) -> bool:
        log_probs = self.locals.get("log_probs")
        rewards = self.locals.get("rewards")
        if log_probs is None or rewards is None:
            raise ValueError(
                "ActionEntropyBonusCallback needs an on-policy algorithm (PPO, A2C, TRPO), "
                f"got {type(self.model).__name__}"
            )
        neg_log_pi = -np.asarray(
            log_probs.detach().cpu().numpy() if isinstance(log_probs, torch.Tensor) else log_probs, dtype=np.float64
        ).reshape(rewards.shape)
        if self._centre is not None and self._half_width is not None:
            neg_log_pi = neg_log_pi + _log_tanh_jacobian(
                np.asarray(self.locals["actions"], dtype=np.float64).reshape(rewards.size, -1),
                self._centre,
                self._half_width,
            ).reshape(rewards.shape)
        bonus = self.beta * neg_log_pi
        for info, r in zip(self.locals.get("infos") or [], rewards.tolist()):
            info.setdefault("extrinsic_reward", r)  # as the bonus wrappers: the reward before any bonus
        rewards += bonus.astype(rewards.dtype)
        self.stats.add(bonus.ravel(), neg_log_pi.ravel())
        return True

    def _on_rollout_end(self) -> None:
        self.logger.record("bonus/beta", self.beta)
        for key, value in self.stats.pop().items():
            self.logger.record(key, value)


def _log_tanh_jacobian(actions: np.ndarray, centre: np.ndarray, half_width: np.ndarray) -> np.ndarray:
    """``sum_i log(1 - tanh(u_i)^2)`` over the last axis, ``u = (actions - centre) / half_width``:
    the log of the derivative of ``centre + half_width * tanh(u)`` by the action, computed as
    ``2 * (log 2 - u - softplus(-2 u))``, exact for large ``|u|`` where ``tanh(u)^2`` rounds to 1."""
    u = (actions - centre) / half_width
    return np.sum(2.0 * (np.log(2.0) - u - np.logaddexp(0.0, -2.0 * u)), axis=-1)


def _positive_int(name: str, value: object, low: int = 1) -> int:
    """``value`` if it is an int (not a bool) >= ``low``, else a ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError(f"{name} must be an int >= {low}, got {value!r}")
    return value


class SelfImitationCallback(BaseCallback):
    """Self-imitation of the successful episodes: after every update of the algorithm, a few
    gradient steps that raise the policy's log-likelihood of the actions it took in episodes
    that reached the reward.

    After Oh et al. (2018), *Self-Imitation Learning*, whose loss weighs each stored action by
    ``max(R - V(s), 0)``. Here the value function estimates the return of the bonus-including
    reward, which is not the return to imitate, so the weight is replaced by a filter: only
    episodes whose extrinsic return exceeds ``reward_threshold`` are kept, each up to its last
    rewarded step (what the agent did after it cannot have earned the reward), and every kept
    action weighs the same. As in that paper, each action's negative log-likelihood is clipped
    at ``max_nlogp``, so actions the policy now finds very unlikely stop pulling on it.

    The extrinsic reward is ``info["extrinsic_reward"]`` where a bonus wrapper wrote it (the
    reward SB3 stores may include the bonus), else the step's reward. The steps train the
    actor only (its feature extractor, latent net and action head, and ``log_std`` only with
    ``train_log_std=True``; never the critic), with their own Adam optimizer, so the
    algorithm's optimizer state is untouched. A policy may supply each step's gradient itself
    through a method ``imitation_grad_(obs, actions, max_nlogp, train_log_std)`` that sets the
    ``.grad`` of those parameters for this loss and returns the loss, or ``None`` to leave the
    step to autograd
    (:meth:`~sb3_latent_bonus.experiments.algorithms.LeanMlpPolicy.imitation_grad_` writes
    it out by hand).
    They run when the next rollout starts, that is after each ``train()``, and log
    ``sil/loss``, ``sil/transitions``, ``sil/episodes`` and ``sil/lowest_kept_return``.
    Observations are stored as the policy saw them (under ``VecNormalize``: normalised with
    the statistics of that step). The buffer is not saved with the model. Until the first kept
    episode ends the callback changes nothing: a run takes the same steps as without it
    (tested).

    :param n_updates: gradient steps after every update (0: only record).
    :param batch_size: stored transitions per step (all of them when fewer are stored).
    :param buffer_size: transitions kept; the oldest are dropped first.
    :param learning_rate: of the callback's Adam optimizer.
    :param max_nlogp: clip of each action's negative log-likelihood.
    :param reward_threshold: an episode is kept when its extrinsic return exceeds this.
    :param keep_best: keep only this many episodes, those of the highest extrinsic return: a
        newly kept episode beyond them drops the one of the lowest return (of equal returns,
        the oldest), so the policy imitates its best successes rather than every lucky one
        (the top-K buffer of Guo et al., 2018, *Generative Adversarial Self-Imitation
        Learning*). ``None`` (default): every successful episode, up to ``buffer_size``
        transitions.
    :param train_log_std: also fit the Gaussian policy's ``log_std`` (state-independent) to the
        kept actions, as SIL's loss does; off by default, so the action noise stays the
        algorithm's.
    :param seed: of the minibatch draws (default: the algorithm's seed).
    :param optimizer_kwargs: further arguments of the callback's ``torch.optim.Adam`` (its
        learning rate is ``learning_rate``), e.g. ``{"fused": True}``: torch's fused kernel,
        the same update to float rounding and cheaper on CPU (the experiments' runs use it).
    """

    def __init__(
        self,
        n_updates: int = 4,
        batch_size: int = 256,
        buffer_size: int = 50_000,
        learning_rate: float = 3e-4,
        max_nlogp: float = 5.0,
        reward_threshold: float = 0.0,
        keep_best: int | None = None,
        train_log_std: bool = False,
        seed: int | None = None,
        optimizer_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose)
        _positive_int("n_updates", n_updates, low=0)
        _positive_int("batch_size", batch_size)
        _positive_int("buffer_size", buffer_size)
        if keep_best is not None:
            _positive_int("keep_best", keep_best)
        for name, number in (("learning_rate", learning_rate), ("max_nlogp", max_nlogp)):
            if isinstance(number, bool) or not isinstance(number, (int, float)) or not number > 0:
                raise ValueError(f"{name} must be a number > 0, got {number!r}")
        if isinstance(reward_threshold, bool) or not isinstance(reward_threshold, (int, float)):
            raise ValueError(f"reward_threshold must be a number, got {reward_threshold!r}")
        self.n_updates, self.batch_size, self.buffer_size = n_updates, batch_size, buffer_size
        self.learning_rate, self.max_nlogp = float(learning_rate), float(max_nlogp)
        self.reward_threshold = float(reward_threshold)
        self.keep_best = keep_best
        self.train_log_std = bool(train_log_std)
        self.seed = seed
        self.optimizer_kwargs = _adam_kwargs(optimizer_kwargs, self.learning_rate)
        #: stored transitions: observation batches and actions, episode by episode in the order
        #: they were kept.
        self.observations: list[object] = []
        self.actions: list[np.ndarray] = []
        #: extrinsic return and stored length of each stored episode, in the same order.
        self.episode_returns: list[float] = []
        self.episode_lengths: list[int] = []
        #: successful episodes kept so far (also those dropped since).
        self.kept_episodes = 0
        self._episodes: list[list[tuple[object, np.ndarray, float]]] = []
        self._updated_once = False
        self._optimizer: torch.optim.Optimizer | None = None
        self._policy_params: list[torch.nn.Parameter] = []
        self._rng = np.random.default_rng(seed)

    def _init_callback(self) -> None:
        from stable_baselines3.common.policies import ActorCriticPolicy

        if not isinstance(self.model, OnPolicyAlgorithm):
            raise ValueError(
                f"SelfImitationCallback needs an on-policy algorithm (PPO, A2C, TRPO), got {type(self.model).__name__}"
            )
        policy = self.model.policy
        if not isinstance(policy, ActorCriticPolicy):
            raise ValueError(f"SelfImitationCallback needs an ActorCriticPolicy, got {type(policy).__name__}")
        params = {id(p): p for p in policy.pi_features_extractor.parameters()}
        for module in (policy.mlp_extractor.policy_net, policy.action_net):
            params.update({id(p): p for p in module.parameters()})
        log_std = getattr(policy, "log_std", None)
        if self.train_log_std:
            if not isinstance(log_std, torch.nn.Parameter):
                raise ValueError(
                    f"train_log_std=True needs a policy with a log_std parameter (a Gaussian policy); "
                    f"{type(policy).__name__} over {self.model.action_space} has none"
                )
            params[id(log_std)] = log_std
        self._optimizer = torch.optim.Adam(list(params.values()), lr=self.learning_rate, **self.optimizer_kwargs)
        self._policy_params = list(policy.parameters())  # all of them, cleared after each step
        if self.seed is None and self.model.seed is not None:
            self._rng = np.random.default_rng(self.model.seed)
        self._episodes = [[] for _ in range(self.model.n_envs)]

    @property
    def n_transitions(self) -> int:
        """Transitions stored now."""
        return len(self.actions)

    def _on_step(self) -> bool:
        obs, actions = self.model._last_obs, self.locals.get("actions")  # the step's observation and action
        rewards, dones, infos = self.locals.get("rewards"), self.locals.get("dones"), self.locals.get("infos")
        if actions is None or rewards is None or dones is None or infos is None or obs is None:
            raise ValueError("SelfImitationCallback needs an on-policy algorithm's collect_rollouts (PPO, A2C, TRPO)")
        actions = np.asarray(actions)
        for i, episode in enumerate(self._episodes):
            extrinsic = float(infos[i].get("extrinsic_reward", rewards[i]))
            episode.append((_copy_row(obs, i), actions[i].copy(), extrinsic))
            if dones[i]:
                self._keep(episode)
                self._episodes[i] = []
        return True

    def _keep(self, episode: list[tuple[object, np.ndarray, float]]) -> None:
        rewards = [r for _, _, r in episode]
        if sum(rewards) <= self.reward_threshold:
            return
        last = max(t for t, r in enumerate(rewards) if r > 0) if any(r > 0 for r in rewards) else len(episode) - 1
        for obs, action, _ in episode[: last + 1]:
            self.observations.append(obs)
            self.actions.append(action)
        self.episode_returns.append(float(sum(rewards)))
        self.episode_lengths.append(last + 1)
        self.kept_episodes += 1
        if self.keep_best is not None and len(self.episode_returns) > self.keep_best:
            self._drop_episode(int(np.argmin(self.episode_returns)))  # argmin: the oldest of equal returns
        excess = len(self.actions) - self.buffer_size
        while excess > 0:  # the oldest transitions first, and with them the episodes they end
            if self.episode_lengths[0] <= excess:
                excess -= self.episode_lengths[0]
                self._drop_episode(0)
            else:
                del self.observations[:excess], self.actions[:excess]
                self.episode_lengths[0] -= excess
                excess = 0

    def _drop_episode(self, index: int) -> None:
        start = sum(self.episode_lengths[:index])
        stop = start + self.episode_lengths[index]
        del self.observations[start:stop], self.actions[start:stop]
        del self.episode_returns[index], self.episode_lengths[index]

    def _on_rollout_start(self) -> None:
        if not self._updated_once:  # the first rollout: no update has run yet
            self._updated_once = True
            return
        self.update()

    def update(self) -> float | None:
        """Take ``n_updates`` self-imitation steps now; the mean loss, or ``None`` without any
        stored transition."""
        from stable_baselines3.common.policies import ActorCriticPolicy
        from stable_baselines3.common.utils import obs_as_tensor

        if self._optimizer is None:
            raise RuntimeError("SelfImitationCallback.update() before the callback was initialised by learn()")
        self.logger.record("sil/transitions", self.n_transitions)
        self.logger.record("sil/episodes", self.kept_episodes)
        if self.episode_returns:
            self.logger.record("sil/lowest_kept_return", min(self.episode_returns))
        if not self.actions or self.n_updates == 0:
            return None
        policy = cast(ActorCriticPolicy, self.model.policy)
        params = list(policy.parameters())
        if len(params) != len(self._policy_params) or any(a is not b for a, b in zip(params, self._policy_params)):
            self._parameters_changed(policy, params)
        discrete = isinstance(self.model.action_space, spaces.Discrete)
        losses = []
        n = len(self.actions)
        batch = min(self.batch_size, n)
        if n <= 2 * self.n_updates * batch:
            # The minibatches take at least half as many rows as are stored: one stack of every
            # stored transition costs less per row than many small ones. The same values.
            all_obs, all_actions = stack_batches(self.observations), np.stack(self.actions)

            def take(rows: np.ndarray) -> tuple[Any, np.ndarray]:
                return map_batch(operator.itemgetter(rows), all_obs), all_actions[rows]

        else:

            def take(rows: np.ndarray) -> tuple[Any, np.ndarray]:
                return stack_batches([self.observations[j] for j in rows]), np.stack([self.actions[j] for j in rows])

        # a policy may write the step's gradient itself (the experiments' LeanMlpPolicy does)
        manual = getattr(policy, "imitation_grad_", None)
        policy.set_training_mode(True)
        for _ in range(self.n_updates):
            batch_obs, batch_actions = take(self._rng.choice(n, size=batch, replace=False))
            obs = obs_as_tensor(batch_obs, policy.device)
            actions = torch.as_tensor(batch_actions, device=policy.device)
            if discrete:
                actions = actions.long().flatten()
            loss = None if manual is None else manual(obs, actions, self.max_nlogp, self.train_log_std)
            if loss is None:
                log_prob = policy.get_distribution(obs).log_prob(actions)
                loss = torch.clamp(-log_prob, max=self.max_nlogp).mean()
                self._optimizer.zero_grad()
                loss.backward()
            self._optimizer.step()
            for param in self._policy_params:  # log_std's and the critic's too: the algorithm's next step starts clean
                param.grad = None  # policy.zero_grad(set_to_none=True) without walking the modules
            losses.append(float(loss.detach()))
        policy.set_training_mode(False)
        mean = float(np.mean(losses))
        self.logger.record("sil/loss", mean)
        return mean

    def _parameters_changed(self, policy: Any, params: list[torch.nn.Parameter]) -> None:
        """The policy's parameters were replaced since the last update (a new ``log_std``, by
        :func:`sde_to_gaussian`): drop the replaced ones from the optimizer (and their state),
        take the new ``log_std`` in with ``train_log_std``."""
        assert self._optimizer is not None
        self._policy_params = params
        alive = {id(p) for p in params}
        for group in self._optimizer.param_groups:
            for p in group["params"]:
                if id(p) not in alive:
                    self._optimizer.state.pop(p, None)
            group["params"] = [p for p in group["params"] if id(p) in alive]
        log_std = getattr(policy, "log_std", None)
        held = {id(p) for group in self._optimizer.param_groups for p in group["params"]}
        if self.train_log_std and isinstance(log_std, torch.nn.Parameter) and id(log_std) not in held:
            self._optimizer.param_groups[0]["params"].append(log_std)


def _adam_kwargs(optimizer_kwargs: dict[str, Any] | None, learning_rate: float) -> dict[str, Any]:
    """``optimizer_kwargs`` checked by building a ``torch.optim.Adam`` with them on one tensor."""
    if optimizer_kwargs is None:
        return {}
    if not isinstance(optimizer_kwargs, dict):
        raise ValueError(
            f"optimizer_kwargs must be a dict of torch.optim.Adam arguments or None, got {optimizer_kwargs!r}"
        )
    if "lr" in optimizer_kwargs or "params" in optimizer_kwargs:
        raise ValueError("optimizer_kwargs must not hold 'lr' or 'params': the learning rate is learning_rate")
    try:
        torch.optim.Adam([torch.zeros(1, requires_grad=True)], lr=learning_rate, **optimizer_kwargs)
    except (TypeError, ValueError, RuntimeError) as exc:
        raise ValueError(f"optimizer_kwargs do not fit torch.optim.Adam: {exc}") from None
    return dict(optimizer_kwargs)


class _SuccessCounter(BaseCallback):
    """Counts the training episodes whose extrinsic return exceeds ``reward_threshold`` (read
    as :class:`SelfImitationCallback` reads it: ``info["extrinsic_reward"]`` where a bonus wrote
    it, else the step's reward) in :attr:`successes`."""

    def __init__(self, reward_threshold: float = 0.0, verbose: int = 0) -> None:
        super().__init__(verbose)
        if isinstance(reward_threshold, bool) or not isinstance(reward_threshold, (int, float)):
            raise ValueError(f"reward_threshold must be a number, got {reward_threshold!r}")
        self.reward_threshold = float(reward_threshold)
        #: successful episodes seen so far.
        self.successes = 0
        self._returns = np.zeros(0)

    def _init_callback(self) -> None:
        buffer = getattr(self.model, "rollout_buffer", None)
        if not isinstance(self.model, OnPolicyAlgorithm) or not hasattr(buffer, "buffer_size"):
            raise ValueError(
                f"{type(self).__name__} needs an on-policy algorithm (PPO, A2C, TRPO), got {type(self.model).__name__}"
            )
        self._returns = np.zeros(self.model.n_envs)

    def _on_step(self) -> bool:
        rewards, dones, infos = self.locals.get("rewards"), self.locals.get("dones"), self.locals.get("infos")
        if rewards is None or dones is None or infos is None:
            raise ValueError(f"{type(self).__name__} needs an on-policy algorithm's collect_rollouts (PPO, A2C, TRPO)")
        for i, info in enumerate(infos):
            self._returns[i] += float(info.get("extrinsic_reward", rewards[i]))
            if dones[i]:
                self.successes += int(self._returns[i] > self.reward_threshold)
                self._returns[i] = 0.0
        return True


class _SwitchOnSuccess(_SuccessCounter):
    """A change made once ``n_successes`` successful episodes have ended: marked at the end of
    the rollout in which the last of them ends (:meth:`_on_switch_marked`; that rollout is
    trained on as it was collected) and made when the next rollout starts (:meth:`_switch`)."""

    def __init__(self, n_successes: int = 1, reward_threshold: float = 0.0, verbose: int = 0) -> None:
        self.n_successes = _positive_int("n_successes", n_successes)
        super().__init__(reward_threshold, verbose)
        #: the env step at the end of the rollout that made the change (``None``: not yet).
        self.switched_at: int | None = None
        self._pending = False

    @property
    def switched(self) -> bool:
        """Whether the change has been made (it applies to the rollouts from then on)."""
        return self.switched_at is not None and not self._pending

    def _on_rollout_end(self) -> None:
        if self.switched_at is None and self.successes >= self.n_successes:
            self.switched_at = self.model.num_timesteps
            self._pending = True
            self._on_switch_marked()

    def _on_rollout_start(self) -> None:
        if self._pending:
            self._pending = False
            self._switch()

    def _on_switch_marked(self) -> None:
        """Called at the end of the rollout that makes the change (before its update)."""

    def _switch(self) -> None:
        """Called when the next rollout starts: make the change."""


class RolloutLengthOnSuccess(_SwitchOnSuccess):
    """Change the on-policy algorithm's rollout length (``n_steps`` per env) once episodes
    have reached the reward: a schedule that keeps the long rollouts that found the reward and
    then takes more, smaller updates to learn it.

    On the object pusher's validation tasks, rollouts of half the length converted the runs
    that found the reward better but found it in fewer runs (docs: "Experiments"); this
    callback takes the long rollouts until a success and the short ones after it. Until the
    ``n_successes``-th successful episode ends it changes nothing: a run takes the same steps
    as without it (tested).

    An episode succeeds when its extrinsic return exceeds ``reward_threshold``, read as
    :class:`SelfImitationCallback` reads it (``info["extrinsic_reward"]`` where a bonus wrote
    it, else the step's reward). The rollout in which that episode ends is trained on as it
    was collected; the next one has ``n_steps`` steps per env. The algorithm's ``n_steps``
    and its rollout buffer are resized then (the buffer is reallocated, as SB3's ``reset``
    does), so every later rollout, update and callback sees the new length. It logs each
    rollout's length per env (``rollout/n_steps``).

    :param n_steps: rollout length per env after the switch.
    :param n_successes: successful episodes that make the switch.
    :param reward_threshold: an episode succeeds when its extrinsic return exceeds this.
    """

    def __init__(self, n_steps: int, n_successes: int = 1, reward_threshold: float = 0.0, verbose: int = 0) -> None:
        self.n_steps = _positive_int("n_steps", n_steps)
        super().__init__(n_successes, reward_threshold, verbose)
        self._resize_buffer = False

    def _init_callback(self) -> None:
        super()._init_callback()
        if self.n_steps * self.model.n_envs < 2 and getattr(self.model, "normalize_advantage", False):
            raise ValueError(
                f"n_steps={self.n_steps} with {self.model.n_envs} env(s) gives rollouts of one step, which "
                "advantage normalisation cannot use; raise n_steps"
            )

    def _on_rollout_end(self) -> None:
        self.logger.record("rollout/n_steps", self.model.rollout_buffer.buffer_size)  # type: ignore[attr-defined]
        super()._on_rollout_end()

    def _on_switch_marked(self) -> None:
        # learn() passes model.n_steps to the next collect_rollouts, before that rollout's
        # on_rollout_start; this rollout's buffer is trained on first, so it is resized then.
        model = cast(OnPolicyAlgorithm, self.model)
        self._resize_buffer = model.n_steps != self.n_steps
        model.n_steps = self.n_steps
        if self.verbose:
            print(f"RolloutLengthOnSuccess: {self.n_steps} steps per env from step {model.num_timesteps}")

    def _switch(self) -> None:
        if self._resize_buffer:
            buffer = self.model.rollout_buffer  # type: ignore[attr-defined]
            buffer.buffer_size = self.n_steps
            buffer.reset()
            self._resize_buffer = False


class MaxActionStd(_SuccessCounter):
    """Keep a Gaussian policy's action std at most ``max_std``, from the start or once episodes
    have reached the reward.

    On the object pusher, runs whose policy had found the reward but whose action std then grew
    (to 1.3-3.8 on a [-1, 1] action box, where almost every action is clipped to a corner) never
    learnt to repeat it, while 9 of the 10 that did ended with a std of at most 0.5; capping it at 0.5
    after the first success helped the oracle bonus and cost the latent one (docs: "Experiments").
    Before every rollout this callback clamps the policy's state-independent ``log_std`` in
    place to at most ``log(max_std)``, once ``n_successes`` successful episodes have ended (0:
    from the first rollout on). The clamp is a projection after the algorithm's update: the
    update itself (TRPO's KL-constrained step, PPO's epochs) is unchanged. With
    ``n_successes >= 1`` it changes nothing until that many episodes have succeeded. It logs
    the mean action std after the clamp (``train/std_capped``) and whether it is on
    (``train/std_cap_on``).

    An episode succeeds as for :class:`RolloutLengthOnSuccess`. Needs a policy with a
    state-independent Gaussian ``log_std`` (SB3's ``ActorCriticPolicy`` on a ``Box`` action
    space without gSDE).

    :param max_std: the largest action std.
    :param n_successes: successful episodes before the cap applies (0: always).
    :param reward_threshold: an episode succeeds when its extrinsic return exceeds this.
    """

    def __init__(self, max_std: float, n_successes: int = 0, reward_threshold: float = 0.0, verbose: int = 0) -> None:
        if isinstance(max_std, bool) or not isinstance(max_std, (int, float)) or not max_std > 0:
            raise ValueError(f"max_std must be a number > 0, got {max_std!r}")
        self.max_std = float(max_std)
        self.n_successes = _positive_int("n_successes", n_successes, low=0)
        super().__init__(reward_threshold, verbose)
        #: the env step from which the cap applies (``None``: not yet).
        self.on_from: int | None = None

    def _init_callback(self) -> None:
        from stable_baselines3.common.distributions import DiagGaussianDistribution

        super()._init_callback()
        policy = self.model.policy
        log_std = getattr(policy, "log_std", None)
        if not isinstance(getattr(policy, "action_dist", None), DiagGaussianDistribution) or not isinstance(
            log_std, torch.nn.Parameter
        ):
            raise ValueError(
                f"MaxActionStd needs a Gaussian policy with a state-independent log_std (a Box action space, "
                f"use_sde=False); {type(policy).__name__} over {self.model.action_space} has none"
            )

    def _on_rollout_start(self) -> None:
        if self.on_from is None and self.successes >= self.n_successes:
            self.on_from = self.model.num_timesteps
        log_std = cast(torch.nn.Parameter, self.model.policy.log_std)
        if self.on_from is not None:
            with torch.no_grad():
                log_std.clamp_(max=float(np.log(self.max_std)))  # in place: NumPy views of it stay valid
        self.logger.record("train/std_capped", float(log_std.detach().exp().mean()))
        self.logger.record("train/std_cap_on", float(self.on_from is not None))


#: the settings :class:`SettingsOnSuccess` takes that SB3 keeps as schedules (functions of the
#: remaining progress): set as constant ``FloatSchedule``s (``learning_rate`` as ``lr_schedule``).
_SCHEDULED_SETTINGS = {"learning_rate": "lr_schedule", "clip_range": "clip_range", "clip_range_vf": "clip_range_vf"}
#: the numeric settings it takes as they are (those that must be ints: ``_INT_SETTINGS``).
_PLAIN_SETTINGS = (
    "target_kl",
    "ent_coef",
    "vf_coef",
    "max_grad_norm",
    "gamma",
    "gae_lambda",
    "cg_damping",
    "line_search_shrinking_factor",
)
_INT_SETTINGS = (
    "n_epochs",
    "batch_size",
    "n_critic_updates",
    "cg_max_steps",
    "line_search_max_iter",
    "sde_sample_freq",
)
#: the int settings whose smallest value is not 1 (gSDE's -1: noise drawn at each rollout's start only).
_INT_SETTINGS_LOW = {"sde_sample_freq": -1}
#: the settings a rollout buffer copies at its creation, so they are set on it too.
_BUFFER_SETTINGS = ("gamma", "gae_lambda")


class SettingsOnSuccess(_SwitchOnSuccess):
    """Change an on-policy algorithm's settings once episodes have reached the reward: for
    example larger policy steps (PPO's ``learning_rate`` and ``clip_range``, TRPO's
    ``target_kl``) only once there is a success to learn from.

    On the object pusher's validation tasks, PPO's steps were small (an approximate KL of about
    0.005 per update) and its found rewards climbed slowly; larger steps from the start
    converted the runs that found the reward better but found it in fewer runs (docs:
    "Experiments"). This callback keeps the settings that find the reward until a success and
    changes them after it. Until the ``n_successes``-th successful episode ends it changes
    nothing: a run takes the same steps as without it (tested).

    An episode succeeds as for :class:`RolloutLengthOnSuccess`. The rollout in which that
    episode ends is trained on with the old settings; the new ones apply from the next rollout
    on, to every later update. ``learning_rate``, ``clip_range`` and ``clip_range_vf`` become
    constant schedules (SB3 reads them through ``lr_schedule`` and the clip range schedules);
    ``gamma`` and ``gae_lambda`` are set on the rollout buffer too, which computes the returns.
    The rollout length is :class:`RolloutLengthOnSuccess`'s (the buffer must be resized). It
    logs whether the settings have changed (``train/settings_on``).

    :param settings: the new values by attribute name, among ``learning_rate``, ``clip_range``,
        ``clip_range_vf``, ``target_kl``, ``ent_coef``, ``vf_coef``, ``max_grad_norm``,
        ``gamma``, ``gae_lambda``, ``cg_damping``, ``line_search_shrinking_factor`` (numbers),
        ``n_epochs``, ``batch_size``, ``n_critic_updates``, ``cg_max_steps``,
        ``line_search_max_iter`` (ints >= 1) and ``sde_sample_freq`` (an int >= -1: how often
        gSDE draws its exploration noise, for a model with ``use_sde=True``; e.g. noise held
        for an episode until the first success and drawn every step after it); each must be a
        setting of the algorithm trained.
    :param n_successes: successful episodes that make the change.
    :param reward_threshold: an episode succeeds when its extrinsic return exceeds this.
    """

    def __init__(
        self, settings: dict[str, float], n_successes: int = 1, reward_threshold: float = 0.0, verbose: int = 0
    ) -> None:
        known = (*_SCHEDULED_SETTINGS, *_PLAIN_SETTINGS, *_INT_SETTINGS)
        if not isinstance(settings, dict) or not settings:
            raise ValueError(f"settings must be a non-empty dict of setting names to values, got {settings!r}")
        unknown = sorted(str(k) for k in settings if k not in known)
        if unknown:
            hint = "the rollout length is RolloutLengthOnSuccess's"
            raise ValueError(f"settings has unknown names {unknown}; known: {list(known)} ({hint})")
        for name, value in settings.items():
            if name in _INT_SETTINGS:
                _positive_int(f"settings[{name!r}]", value, low=_INT_SETTINGS_LOW.get(name, 1))
            elif isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
                raise ValueError(f"settings[{name!r}] must be a number >= 0, got {value!r}")
        self.settings = dict(settings)
        super().__init__(n_successes, reward_threshold, verbose)

    def _init_callback(self) -> None:
        super()._init_callback()
        missing = [name for name in self.settings if not hasattr(self.model, _SCHEDULED_SETTINGS.get(name, name))]
        if missing:
            raise ValueError(
                f"settings {missing} are not settings of {type(self.model).__name__}; pass only its own "
                "(e.g. clip_range for PPO, target_kl for TRPO)"
            )
        if "sde_sample_freq" in self.settings and not getattr(self.model, "use_sde", False):
            raise ValueError(
                "settings['sde_sample_freq'] changes how often gSDE draws its noise: it needs a model "
                "made with use_sde=True"
            )

    def _on_rollout_end(self) -> None:
        super()._on_rollout_end()
        self.logger.record("train/settings_on", float(self.switched))

    def _switch(self) -> None:
        from stable_baselines3.common.utils import FloatSchedule

        model = self.model
        for name, value in self.settings.items():
            if name in _SCHEDULED_SETTINGS:
                if name == "learning_rate":
                    model.learning_rate = float(value)
                setattr(model, _SCHEDULED_SETTINGS[name], FloatSchedule(float(value)))
            else:
                setattr(model, name, value if name in _INT_SETTINGS else float(value))
                if name in _BUFFER_SETTINGS:
                    setattr(model.rollout_buffer, name, float(value))  # type: ignore[attr-defined]
        if self.verbose:
            print(f"SettingsOnSuccess: {self.settings} from step {model.num_timesteps}")


class GaussianOnSuccess(_SwitchOnSuccess):
    """Replace a gSDE policy's exploration noise by a diagonal Gaussian with a
    state-independent std (SB3's policy without ``use_sde``) once episodes have reached the
    reward: noise that is correlated over time, or over states, until a success, and the plain
    Gaussian policy after it.

    gSDE (SB3's ``use_sde=True``) makes the action's variance a function of the state, ``latent
    ** 2 @ std ** 2`` with ``latent`` the actor's last hidden layer; held for many steps, its
    noise found the object pusher's reward in more runs than the Gaussian's, but those runs
    converted less, also with fresh noise at every step after the first success (docs:
    "Experiments"). This callback keeps gSDE until the ``n_successes``-th successful episode
    ends and then changes the policy's distribution: the mean action is kept (the same action
    head on the same layers), and the new ``log_std`` is the log of the root-mean-square of
    gSDE's action std over the observations of the rollout in which that episode ended,
    computed with the policy as it is at the switch. Until then it changes nothing: a run
    takes the same steps as without it (tested).

    The rollout in which that episode ends is trained on with gSDE; the Gaussian applies from
    the next rollout on. The policy and the algorithm get ``use_sde=False`` (a saved model
    loads as a Gaussian one), the new ``log_std`` replaces the old one in the policy's
    optimizer (with fresh optimizer state), and a policy with a method ``distribution_changed()``
    (the experiments' ``LeanMlpPolicy``) is told. It logs whether the switch has been made
    (``train/gaussian_on``) and the std it starts from (``train/gaussian_start_std``, the mean
    over the action's entries).

    An episode succeeds as for :class:`RolloutLengthOnSuccess`.

    :param n_successes: successful episodes that make the switch.
    :param reward_threshold: an episode succeeds when its extrinsic return exceeds this.
    :param max_observations: at most this many of the rollout's observations (evenly spaced)
        give the new std.
    """

    def __init__(
        self, n_successes: int = 1, reward_threshold: float = 0.0, max_observations: int = 4096, verbose: int = 0
    ) -> None:
        self.max_observations = _positive_int("max_observations", max_observations)
        super().__init__(n_successes, reward_threshold, verbose)
        self._observations: Any = None
        #: the std (one entry per action dimension) the Gaussian started from (``None``: not yet).
        self.start_std: np.ndarray | None = None

    def _init_callback(self) -> None:
        from stable_baselines3.common.distributions import StateDependentNoiseDistribution

        super()._init_callback()
        dist = getattr(self.model.policy, "action_dist", None)
        if not isinstance(dist, StateDependentNoiseDistribution) or not getattr(self.model, "use_sde", False):
            raise ValueError(
                "GaussianOnSuccess replaces gSDE's noise by a Gaussian: it needs a model made with use_sde=True; "
                f"{type(self.model).__name__}'s policy has {type(dist).__name__}"
            )
        if dist.bijector is not None:
            raise ValueError(
                "GaussianOnSuccess needs a policy without squash_output: a diagonal Gaussian has no tanh squashing"
            )
        if getattr(self.model.policy, "lstm_actor", None) is not None:
            raise ValueError(
                "GaussianOnSuccess needs a feed-forward policy: a recurrent one's distribution needs its LSTM states"
            )

    def _on_rollout_end(self) -> None:
        super()._on_rollout_end()
        self.logger.record("train/gaussian_on", float(self.switched))

    def _on_switch_marked(self) -> None:
        buffer = cast(OnPolicyAlgorithm, self.model).rollout_buffer
        n = buffer.buffer_size * buffer.n_envs
        rows = np.linspace(0, n - 1, min(n, self.max_observations)).round().astype(np.int64)

        def flat(a: np.ndarray) -> np.ndarray:
            return a.reshape(n, *a.shape[2:])[rows]  # indexing by an array copies

        self._observations = map_batch(flat, buffer.observations)  # the buffer is reset before the switch

    def _switch(self) -> None:
        self.start_std = sde_to_gaussian(cast(OnPolicyAlgorithm, self.model), self._observations)
        self._observations = None
        self.logger.record("train/gaussian_start_std", float(self.start_std.mean()))
        if self.verbose:
            print(f"GaussianOnSuccess: std {self.start_std} from step {self.model.num_timesteps}")


def sde_to_gaussian(model: OnPolicyAlgorithm, observations: Any) -> np.ndarray:
    """Turn ``model``'s gSDE policy into a diagonal Gaussian one with the same mean actions and
    a state-independent std: the root-mean-square of gSDE's action std over ``observations``
    (a batch as the policy takes it). Returns that std, one entry per action dimension.

    The policy and the algorithm get ``use_sde=False``; the new ``log_std`` parameter replaces
    the old one in ``policy.optimizer`` (without optimizer state) wherever the optimizer held it
    (SB3's policies give it every parameter); a policy with a method
    ``distribution_changed()`` is told (after everything else)."""
    from stable_baselines3.common.distributions import DiagGaussianDistribution, StateDependentNoiseDistribution
    from stable_baselines3.common.utils import obs_as_tensor

    policy: Any = model.policy
    dist = policy.action_dist
    if not isinstance(dist, StateDependentNoiseDistribution) or dist.bijector is not None:
        raise ValueError(
            f"sde_to_gaussian needs a gSDE policy without squash_output (use_sde=True), got {type(dist).__name__}"
        )
    with torch.no_grad():
        stddev = policy.get_distribution(obs_as_tensor(observations, policy.device)).distribution.stddev
        std = stddev.square().mean(dim=0).sqrt()
    old = policy.log_std
    new = torch.nn.Parameter(std.log().to(old.dtype), requires_grad=old.requires_grad)
    policy.log_std = new
    policy.action_dist = DiagGaussianDistribution(int(std.shape[0]))
    policy.use_sde = False
    policy.dist_kwargs = None
    model.use_sde = False
    optimizer = getattr(policy, "optimizer", None)
    if optimizer is not None:
        for group in optimizer.param_groups:
            group["params"] = [new if p is old else p for p in group["params"]]
        optimizer.state.pop(old, None)
    changed = getattr(policy, "distribution_changed", None)
    if callable(changed):
        changed()
    return std.cpu().numpy()


def _copy_row(batch: Any, i: int) -> Any:
    """A copy of observation ``i`` of a batch (an array, or a dict of arrays)."""
    return map_batch(lambda a: np.array(a[i], copy=True), batch)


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
