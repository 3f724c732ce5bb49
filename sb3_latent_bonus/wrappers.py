"""``LatentEntropyBonusWrapper`` (gymnasium) and ``VecLatentEntropyBonus`` (its VecEnv twin).

Both add ``beta * bonus`` to the reward the moment a step happens, so the bonus is in the
reward SB3 stores in its rollout buffer (SB3 computes returns and advantages before any
``on_rollout_end`` callback could change rewards), the time-limit bootstrap SB3 adds later
stays right, and every on-policy algorithm picks it up (``VAERetrainCallback`` refuses
off-policy ones: their rollouts are a few steps long).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.env_util import is_wrapped
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecNormalize, is_vecenv_wrapped
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from sb3_latent_bonus.bonus import BonusModel, load_bonus_file, save_bonus_file
from sb3_latent_bonus.episodes import EpisodeTracker, SuccessGate
from sb3_latent_bonus.features import (
    FeatureMap,
    IdentityFeatures,
    SliceFeatures,
    map_batch,
    set_batch_row,
    stack_batches,
)
from sb3_latent_bonus.schedules import BetaSchedule

SCORING_MODES = ("auto", "step", "rollout")
EncoderSpec = str | Path | FeatureMap | slice | list[int] | tuple[int, ...] | None


def make_feature_map(encoder: EncoderSpec) -> FeatureMap:
    """Turn the ``encoder`` argument of the wrappers into a feature map.

    :param encoder: a path to a saved encoder (``MultiHeadRewardNet.save``), a loaded encoder or
        any :class:`~sb3_latent_bonus.features.FeatureMap`, a ``slice`` or list of observation
        indices (e.g. ``slice(0, 2)``: the oracle ``o_0``), or ``None`` for the full state.
    """
    if encoder is None:
        return IdentityFeatures()
    if isinstance(encoder, FeatureMap):
        return encoder
    if isinstance(encoder, (slice, list, tuple)):
        return SliceFeatures(encoder)
    if isinstance(encoder, (str, Path)):
        from sb3_latent_bonus.encoder import EncoderFeatures

        return EncoderFeatures.load(encoder)
    if hasattr(encoder, "feature_map"):
        fm = encoder.feature_map()
        if isinstance(fm, FeatureMap):
            return fm
    raise ValueError(
        f"encoder must be a path, a FeatureMap, a slice or list of indices, or None, got {type(encoder).__name__}"
    )


def _check_rewards(rewards: np.ndarray) -> None:
    if not np.isfinite(rewards).all():
        raise ValueError(
            f"the environment returned a non-finite reward ({rewards[~np.isfinite(rewards)][0]}) at env "
            f"{int(np.flatnonzero(~np.isfinite(rewards))[0])}; the bonus wrapper refuses it before it reaches the "
            "learner (fix the env's reward, or clip it in a wrapper below the bonus wrapper)"
        )


def _check_shape(batch: Any, declared: tuple[int, ...] | None, where: str) -> None:
    got = None if batch is None else np.shape(batch)[1:]
    if declared is not None and got != declared:
        raise ValueError(
            f"the envs returned observations{where} of shape {got}, but their observation_space "
            f"declares {declared}; fix the env (the bonus reads observations of the declared shape)"
        )


def _build_model(
    encoder: EncoderSpec, beta: float | dict[str, Any] | BetaSchedule, bonus_model: BonusModel | None, **kwargs: Any
) -> BonusModel:
    if bonus_model is not None:
        if not isinstance(bonus_model, BonusModel):
            raise ValueError(f"bonus_model must be a BonusModel, got {type(bonus_model).__name__}")
        return bonus_model
    return BonusModel(make_feature_map(encoder), beta=beta, **kwargs)


class _BonusState:
    """What both wrappers expose of their bonus model: the freeze flag, episodes and saving."""

    bonus_model: BonusModel
    episodes: EpisodeTracker

    @property
    def training(self) -> bool:
        """False freezes the bonus (evaluation): no latents recorded, no normaliser update."""
        return self.bonus_model.training

    @training.setter
    def training(self, value: bool) -> None:
        self.bonus_model.training = bool(value)

    @property
    def success_gate(self) -> SuccessGate:
        """The rule that switches the bonus off (see ``success_threshold``)."""
        return self.episodes.gate

    def save_bonus(self, path: str | Path) -> Path:
        """Save the bonus state and the success gate to one file, e.g. beside ``model.save``."""
        return save_bonus_file(path, self.bonus_model, self.episodes.gate)


def _gate(
    success_threshold: float | None, success_window: int, gate: SuccessGate | None, anneal: bool = False
) -> SuccessGate:
    return gate if gate is not None else SuccessGate(success_threshold, success_window, anneal)


class LatentEntropyBonusWrapper(_BonusState, gym.Wrapper[Any, Any, Any, Any]):
    """Adds the latent entropy bonus ``beta * (-log p(z))`` to a gymnasium env's reward.

    ``env = LatentEntropyBonusWrapper(gym.make(...), encoder="encoder.pt", beta=0.1)``

    The reward becomes task reward + ``beta * bonus`` of the observation the step produced;
    ``info["extrinsic_reward"]`` and ``info["exploration_bonus"]`` hold the two parts, and at an
    episode end ``info["extrinsic_episode"]`` the task return and length. The wrapper puts an
    SB3 :class:`~stable_baselines3.common.monitor.Monitor` *inside* itself when the env has
    none, so ``rollout/ep_rew_mean`` and ``evaluate_policy`` report the task return, and SB3
    adds no second Monitor outside. Refit the VAE with
    :class:`~sb3_latent_bonus.callbacks.VAERetrainCallback`.

    With ``SubprocVecEnv`` each worker would own a copy of the model that the callback cannot
    refit: use :class:`VecLatentEntropyBonus` on the VecEnv instead (the callback refuses this
    set-up with that advice).

    :param env: the env; flat ``Box`` observations (other spaces need a matching feature map).
    :param encoder: see :func:`make_feature_map` (path, feature map, slice, or ``None``).
    :param beta: bonus weight or schedule (see :class:`~sb3_latent_bonus.bonus.BonusModel`).
    :param bonus_model: an existing model to share (then ``encoder``, ``beta`` and
        ``bonus_kwargs`` are ignored).
    :param success_threshold: switch the bonus off for good once this fraction of the last
        ``success_window`` episodes succeeded (a task reward > 0 or ``info["is_success"]``);
        ``None`` (default) never.
    :param success_window: number of recent episodes for ``success_threshold``.
    :param success_anneal: also fade the bonus linearly from the first success to the
        switch-off (:class:`~sb3_latent_bonus.episodes.SuccessGate`'s ``anneal``).
    :param monitor: put a Monitor inside when the env has none (default True).
    :param bonus_kwargs: more arguments of :class:`~sb3_latent_bonus.bonus.BonusModel`.
    """

    def __init__(
        self,
        env: gym.Env,
        encoder: EncoderSpec = None,
        beta: float | dict[str, Any] | BetaSchedule = 0.1,
        bonus_model: BonusModel | None = None,
        success_threshold: float | None = None,
        success_window: int = 100,
        success_anneal: bool = False,
        monitor: bool = True,
        success_gate: SuccessGate | None = None,
        **bonus_kwargs: Any,
    ) -> None:
        if is_wrapped(env, LatentEntropyBonusWrapper):
            raise ValueError(
                "env already has a LatentEntropyBonusWrapper: two bonus wrappers would both add their bonus; "
                "wrap the env once (combine feature maps into one FeatureMap if you need both)"
            )
        if monitor and not is_wrapped(env, Monitor):
            env = Monitor(env)
        super().__init__(env)
        self.bonus_model = _build_model(encoder, beta, bonus_model, **bonus_kwargs)
        self.bonus_model.check_observation_space(env.observation_space)
        self.episodes = EpisodeTracker(
            1, self.bonus_model, _gate(success_threshold, success_window, success_gate, success_anneal)
        )

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        extrinsic = float(reward)
        _check_rewards(np.array([extrinsic]))
        bonus = float(self.bonus_model.bonus(map_batch(lambda a: np.asarray(a)[None], obs))[0])
        info["extrinsic_reward"] = extrinsic
        info["exploration_bonus"] = bonus
        self.episodes.step(np.array([extrinsic]))
        if terminated or truncated:
            self.episodes.end(0, info)
        return obs, float(self.bonus_model.reward(extrinsic, bonus)), terminated, truncated, info

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        self.episodes.reset_envs()
        return self.env.reset(**kwargs)


class VecLatentEntropyBonus(_BonusState, VecEnvWrapper):
    """The VecEnv twin of :class:`LatentEntropyBonusWrapper`: scores all envs in one batch, in
    the main process.

    Place it directly on the VecEnv of raw observations, *below* VecNormalize
    (``VecNormalize(VecLatentEntropyBonus(venv, ...))``): latents come from raw observations,
    as the encoder was trained on them. At an episode end the bonus of the last step is that of
    ``info["terminal_observation"]``, the observation the step really produced (a VecEnv
    returns the next episode's first observation).

    Scoring. With ``scoring="auto"`` (default) and
    :class:`~sb3_latent_bonus.callbacks.VAERetrainCallback` on an on-policy algorithm (PPO,
    A2C, TRPO), the wrapper only records the observations during a rollout and the callback
    scores the whole rollout in one batch at its end, adds the bonus to the rollout buffer's
    rewards (which already hold SB3's time-limit bootstrap) and recomputes returns and
    advantages: one batched call instead of one per step. The bonus is then added after
    VecNormalize's reward scaling (the bonus has its own normaliser) and
    ``info["exploration_bonus"]`` is not set. ``scoring="step"`` scores every step (any
    algorithm; ``info["exploration_bonus"]`` every step); without the callback the wrapper
    always scores every step. ``scoring="rollout"`` is ``"auto"`` that raises if the algorithm
    cannot be relabelled.

    :param venv: the VecEnv (``DummyVecEnv`` or ``SubprocVecEnv``), no VecNormalize below.
    :param encoder: see :func:`make_feature_map`.
    :param beta: bonus weight or schedule.
    :param bonus_model: an existing model to use (then ``encoder``, ``beta``, ``bonus_kwargs``
        are ignored).
    :param success_threshold: switch the bonus off for good once this fraction of the last
        ``success_window`` episodes (of all envs) succeeded; ``None`` (default) never.
    :param success_window: number of recent episodes for ``success_threshold``.
    :param success_anneal: also fade the bonus linearly from the first success to the
        switch-off (:class:`~sb3_latent_bonus.episodes.SuccessGate`'s ``anneal``).
    :param scoring: ``"auto"``, ``"step"`` or ``"rollout"``.
    :param success_gate: an existing gate (from a saved state; then ``success_threshold`` and
        ``success_window`` are ignored).
    :param bonus_kwargs: more arguments of :class:`~sb3_latent_bonus.bonus.BonusModel`.
    """

    def __init__(
        self,
        venv: VecEnv,
        encoder: EncoderSpec = None,
        beta: float | dict[str, Any] | BetaSchedule = 0.1,
        bonus_model: BonusModel | None = None,
        success_threshold: float | None = None,
        success_window: int = 100,
        success_anneal: bool = False,
        scoring: str = "auto",
        success_gate: SuccessGate | None = None,
        **bonus_kwargs: Any,
    ) -> None:
        if scoring not in SCORING_MODES:
            raise ValueError(f"scoring must be one of {SCORING_MODES}, got {scoring!r}")
        if is_vecenv_wrapped(venv, VecNormalize):
            raise ValueError(
                "VecLatentEntropyBonus must sit below VecNormalize, so latents come from raw observations: "
                "use VecNormalize(VecLatentEntropyBonus(venv, ...)) instead of "
                "VecLatentEntropyBonus(VecNormalize(venv), ...)"
            )
        if is_vecenv_wrapped(venv, VecLatentEntropyBonus) or any(venv.env_is_wrapped(LatentEntropyBonusWrapper)):
            raise ValueError(
                "venv already has a bonus wrapper (VecLatentEntropyBonus, or LatentEntropyBonusWrapper inside "
                "its envs): two bonus wrappers would both add their bonus; "
                "wrap the VecEnv once (combine feature maps into one FeatureMap if you need both)"
            )
        super().__init__(venv)
        self.bonus_model = _build_model(encoder, beta, bonus_model, **bonus_kwargs)
        self.bonus_model.check_observation_space(venv.observation_space)
        self.episodes = EpisodeTracker(
            venv.num_envs, self.bonus_model, _gate(success_threshold, success_window, success_gate, success_anneal)
        )
        self.scoring = scoring
        self.deferred = False
        self._rollout_obs: list[Any] = []  # ObsBatch per step

    def reset(self) -> Any:
        self.episodes.reset_envs()
        return self.venv.reset()

    def defer_scoring(self) -> bool:
        """Let a callback score each rollout at its end (see *Scoring*); False if
        ``scoring="step"``."""
        self.deferred = self.scoring != "step"
        return self.deferred

    def pop_rollout_observations(self) -> Any:
        """The observations recorded since the last call, ``(steps, n_envs, *obs_shape)`` (for a
        ``Dict`` space a dict of such arrays)."""
        if not self._rollout_obs:
            space = self.observation_space
            if isinstance(space, gym.spaces.Dict):
                return {k: np.zeros((0, self.num_envs, *(sub.shape or ()))) for k, sub in space.spaces.items()}
            return np.zeros((0, self.num_envs, *(space.shape or ())))
        out = stack_batches(self._rollout_obs)
        self._rollout_obs = []
        return out

    def step_wait(self) -> VecEnvStepReturn:
        try:
            obs, rewards, dones, infos = self.venv.step_wait()
        except (EOFError, BrokenPipeError, ConnectionResetError) as exc:
            raise RuntimeError(
                f"a worker process of {type(self.venv).__name__} died while stepping ({type(exc).__name__}); "
                "its own error, if it printed one, is above. Try DummyVecEnv to see the env's traceback here"
            ) from exc
        ended = np.flatnonzero(dones)
        produced = map_batch(lambda a: np.array(a, copy=True), obs)
        self._check_shapes(produced)
        for i in ended:
            terminal = infos[i].get("terminal_observation")
            if terminal is not None:
                set_batch_row(produced, int(i), terminal)
        model = self.bonus_model
        extrinsic = np.asarray(rewards, dtype=np.float64)
        _check_rewards(extrinsic)
        for info, r in zip(infos, extrinsic.tolist()):
            info["extrinsic_reward"] = r
        if self.deferred:
            # Scored at the end of the rollout by VAERetrainCallback (one batch).
            self._rollout_obs.append(produced)
            total = np.zeros_like(rewards) if model.pure_exploration else rewards
        else:
            weighted = model.bonus(produced)
            for info, b in zip(infos, weighted.tolist()):
                info["exploration_bonus"] = b
            total = np.asarray(model.reward(extrinsic, weighted), dtype=np.float32)
        self.episodes.step(extrinsic)
        for j in ended.tolist():
            self.episodes.end(j, infos[j])
        return obs, total, dones, infos

    def _check_shapes(self, obs: Any) -> None:
        """Refuse observations whose shape is not the declared space's (every key of a Dict)."""
        space = self.observation_space
        if isinstance(space, gym.spaces.Dict) and isinstance(obs, dict):
            for key, sub in space.spaces.items():
                _check_shape(obs.get(key), sub.shape, f"[{key!r}]")
        else:
            _check_shape(obs, space.shape, "")

    @classmethod
    def load(cls, path: str | Path, venv: VecEnv, **kwargs: Any) -> VecLatentEntropyBonus:
        """Wrap ``venv`` with the bonus state and success gate saved at ``path`` (as
        ``VecNormalize.load``); ``kwargs`` go to the constructor (e.g. ``scoring``)."""
        model, gate = load_bonus_file(path)
        return cls(venv, bonus_model=model, success_gate=gate, **kwargs)
