"""A fast Stable-Baselines3 VecEnv of object-pusher arenas.

``make_vec_env("sb3_latent_bonus/ObjectPusher-v0", n_envs=N)`` builds a ``DummyVecEnv`` of N
wrapper chains ``Monitor(TimeLimit(OrderEnforcing(PassiveEnvChecker(ObjectPusherEnv))))``. The
arena itself steps in about 10 microseconds, so the four wrapper calls per env and step and the
``deepcopy`` of the observations and infos that ``DummyVecEnv`` makes are about a third of the
time of a step (8 envs, random actions: about 1.35 times as many steps per second without
them). :class:`PusherVecEnv` steps N bare
:class:`~sb3_latent_bonus.envs.ObjectPusherEnv` instances and does the work of those wrappers
itself, with the same results: same observations, rewards, dones and infos, the same
``info["episode"]`` that SB3's ``Monitor`` writes, the same seeding as ``make_vec_env``. Use it
(or :func:`make_pusher_vec_env`) wherever ``make_vec_env(ENV_ID, ...)`` was used::

    venv = make_pusher_vec_env(n_envs=8, seed=0, env_kwargs={"task_id": 3})
    model = PPO("MlpPolicy", VecNormalize(venv)).learn(100_000)
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Mapping, Sequence
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import EnvSpec
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

from sb3_latent_bonus import ENV_ID  # the id the arenas' ``spec`` carries
from sb3_latent_bonus.envs.object_pusher import ObjectPusherEnv

_ENTRY_POINT = "sb3_latent_bonus.envs.object_pusher:ObjectPusherEnv"
_NEEDS_RESET = "Tried to step environment that needs reset"  # SB3 Monitor's message


class PusherVecEnv(VecEnv):
    """``n_envs`` object-pusher arenas as one SB3 VecEnv, without per-env gymnasium wrappers.

    It behaves as ``make_vec_env(ENV_ID, n_envs, seed=seed, env_kwargs=env_kwargs)`` (a
    ``DummyVecEnv`` of ``Monitor(TimeLimit(...))`` chains) does, step for step:

    * **Time limit** (gymnasium's ``TimeLimit``): an episode is truncated at its
      ``max_episode_steps``-th step; the arena itself never terminates, but an env that returns
      ``terminated=True`` ends its episode there.
    * **Auto-reset** (``DummyVecEnv``): at an episode end the env is reset (no seed, no options)
      and its reset observation returned; ``infos[i]["terminal_observation"]`` holds the last
      observation of the episode, ``self.reset_infos[i]`` the reset info, and
      ``infos[i]["TimeLimit.truncated"]`` is ``truncated and not terminated`` at every step.
    * **Monitor**: at an episode end ``infos[i]["episode"] = {"r": round(return, 6), "l":
      length, "t": round(seconds since construction, 6)}``, the return summed over Python
      floats as ``Monitor`` sums it; stepping an env before its first reset raises
      ``RuntimeError``. Because this VecEnv writes ``Monitor``'s info,
      :meth:`env_is_wrapped` answers True for ``Monitor`` (so ``evaluate_policy`` counts
      episodes from ``info["episode"]``) and False for other wrapper classes.
    * **Seeding and options** (``VecEnv``): :meth:`seed` and :meth:`set_options` take effect at
      the next :meth:`reset` only. The constructor's ``seed`` is ``make_vec_env``'s: it calls
      ``self.seed(seed)`` (so env ``i`` gets ``seed + i`` at the first reset; with
      ``seed=None`` a seed drawn from NumPy's global generator) and, if given, seeds the action
      space of env ``i`` with ``seed + i`` (``self.action_space`` is env 0's).
    * :meth:`get_attr`, :meth:`set_attr` and :meth:`env_method` act on the arenas
      (``self.envs``, bare :class:`ObjectPusherEnv` instances), e.g.
      ``env_method("set_task", task_id=5, indices=[0])``; ``env_method("reset", ...)`` and
      ``env_method("step", action)`` go through the time limit and episode bookkeeping as they
      go through ``Monitor`` and ``TimeLimit`` in a ``DummyVecEnv``.

    Differences from ``make_vec_env``: ``env_kwargs`` are passed to :class:`ObjectPusherEnv`
    as given (``make_vec_env`` adds ``render_mode="rgb_array"``; :func:`make_pusher_vec_env`
    does too); the time limit is the ``max_episode_steps`` argument, not an ``env_kwargs``
    key; ``set_attr`` sets the arena's attribute (a ``DummyVecEnv`` sets it on the outer
    ``Monitor`` wrapper, where the env never sees it) and ``get_attr`` reads the arena's (a
    ``DummyVecEnv`` reads a wrapper's first); ``env_is_wrapped(TimeLimit)`` is False; no
    ``Monitor`` CSV files are written.

    :param n_envs: number of arenas.
    :param env_kwargs: keyword arguments of each :class:`ObjectPusherEnv`, e.g.
        ``{"task_id": 3, "render_mode": "rgb_array"}``.
    :param max_episode_steps: steps after which an episode is truncated (100, as registered).
    :param seed: seed of env 0 at the first reset (env ``i`` gets ``seed + i``) and of the
        action spaces, as ``make_vec_env(seed=...)``.

    >>> venv = PusherVecEnv(2, env_kwargs={"task_id": 3}, seed=0)
    >>> venv.reset().shape
    (2, 18)
    >>> obs, rewards, dones, infos = venv.step(np.zeros((2, 2), dtype=np.float32))
    >>> obs.dtype, rewards.dtype, dones.dtype, sorted(infos[0])
    (dtype('float32'), dtype('float32'), dtype('bool'), ['TimeLimit.truncated', 'distance', 'is_success'])
    """

    actions: np.ndarray | None

    def __init__(
        self,
        n_envs: int,
        env_kwargs: dict[str, Any] | None = None,
        max_episode_steps: int = 100,
        seed: int | None = None,
    ) -> None:
        _check_count("n_envs", n_envs)
        _check_count("max_episode_steps", max_episode_steps)
        if env_kwargs is not None and not isinstance(env_kwargs, Mapping):
            raise ValueError(f"env_kwargs must be a dict or None, got {type(env_kwargs).__name__}")
        if env_kwargs is not None and "max_episode_steps" in env_kwargs:
            raise ValueError(
                "env_kwargs must not hold 'max_episode_steps' (ObjectPusherEnv has no such argument); "
                "pass it as PusherVecEnv(max_episode_steps=...)"
            )
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))):
            raise ValueError(f"seed must be an int or None, got {seed!r}")
        n_envs = int(n_envs)
        self.env_kwargs: dict[str, Any] = dict(env_kwargs or {})
        self.max_episode_steps = int(max_episode_steps)
        #: The arenas, bare :class:`ObjectPusherEnv` instances.
        self.envs = [ObjectPusherEnv(**self.env_kwargs) for _ in range(n_envs)]
        for env in self.envs:  # what gym.make(ENV_ID, max_episode_steps=..., **env_kwargs).spec says
            env.spec = EnvSpec(
                ENV_ID, _ENTRY_POINT, max_episode_steps=self.max_episode_steps, kwargs=dict(self.env_kwargs)
            )
        if seed is not None:
            seed = int(seed)
            for i, env in enumerate(self.envs):
                env.action_space.seed(seed + i)
        first = self.envs[0]
        super().__init__(n_envs, first.observation_space, first.action_space)
        self.metadata = first.metadata  # as DummyVecEnv: the env's render_fps for video recorders
        shape = first.observation_space.shape
        assert shape is not None
        self._obs_shape = (n_envs, *shape)
        self._obs_dtype = first.observation_space.dtype
        # Monitor's per-episode rewards; their count is also TimeLimit's elapsed steps.
        self._episode_rewards: list[list[float]] = [[] for _ in range(n_envs)]
        self._needs_reset = [True] * n_envs
        self.t_start = time.time()
        self.actions = None
        self.seed(seed)  # as make_vec_env: seeds for the first reset (random ones for None)

    # --------------------------------------------------------------- one env

    def _reset_env(self, i: int, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset env ``i`` as ``Monitor(TimeLimit(env)).reset(**kwargs)`` does."""
        self._episode_rewards[i] = []
        self._needs_reset[i] = False
        return self.envs[i].reset(**kwargs)

    def _step_env(self, i: int, action: np.ndarray) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step env ``i`` as ``Monitor(TimeLimit(env)).step(action)`` does (no auto-reset)."""
        if self._needs_reset[i]:
            raise RuntimeError(_NEEDS_RESET)
        obs, reward, terminated, truncated, info = self.envs[i].step(action)
        rewards = self._episode_rewards[i]
        rewards.append(float(reward))
        if len(rewards) >= self.max_episode_steps:
            truncated = True
        if terminated or truncated:
            self._needs_reset[i] = True
            info["episode"] = self._episode_info(rewards)
        return obs, reward, terminated, truncated, info

    def _episode_info(self, rewards: list[float]) -> dict[str, Any]:
        # sum() as Monitor calls it: the same float, on any Python version.
        return {"r": round(sum(rewards), 6), "l": len(rewards), "t": round(time.time() - self.t_start, 6)}

    # --------------------------------------------------------------- VecEnv API

    def reset(self) -> VecEnvObs:
        """Reset every env with the pending seeds and options (then cleared), as DummyVecEnv.

        :return: observations ``(n_envs, obs_dim)``; the reset infos are in ``self.reset_infos``.
        """
        obs = np.empty(self._obs_shape, dtype=self._obs_dtype)
        for i in range(self.num_envs):
            maybe_options = {"options": self._options[i]} if self._options[i] else {}
            obs[i], self.reset_infos[i] = self._reset_env(i, seed=self._seeds[i], **maybe_options)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions (one per env) for :meth:`step_wait`."""
        self.actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        """Step every env with the stored actions; reset the envs whose episode ended.

        :return: ``(obs, rewards, dones, infos)`` as DummyVecEnv returns them.
        """
        actions = self.actions
        if actions is None:
            raise RuntimeError("step_wait() called without step_async(actions)")
        n = self.num_envs
        obs_buf = np.empty(self._obs_shape, dtype=self._obs_dtype)
        rewards = np.empty(n, dtype=np.float32)
        dones = np.empty(n, dtype=bool)
        infos: list[dict[str, Any]] = []
        # _step_env inlined: this loop is the hot path.
        envs, episode_rewards, needs_reset = self.envs, self._episode_rewards, self._needs_reset
        limit = self.max_episode_steps
        for i in range(n):
            if needs_reset[i]:
                raise RuntimeError(_NEEDS_RESET)
            obs, reward, terminated, truncated, info = envs[i].step(actions[i])
            ep_rewards = episode_rewards[i]
            ep_rewards.append(float(reward))
            rewards[i] = reward
            if len(ep_rewards) >= limit:
                truncated = True
            if terminated or truncated:
                info["episode"] = self._episode_info(ep_rewards)
                info["TimeLimit.truncated"] = truncated and not terminated
                info["terminal_observation"] = obs
                dones[i] = True
                obs, self.reset_infos[i] = self._reset_env(i)
            else:
                info["TimeLimit.truncated"] = False
                dones[i] = False
            obs_buf[i] = obs
            infos.append(info)
        return obs_buf, rewards, dones, infos

    def close(self) -> None:
        """Close every arena."""
        for env in self.envs:
            env.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        """One RGB image per env (``render_mode="rgb_array"``); ``None`` each, with a warning, else."""
        if self.render_mode != "rgb_array":
            warnings.warn(
                f"The render mode is {self.render_mode}, but this method assumes it is `rgb_array` to obtain images.",
                stacklevel=2,
            )
            return [None for _ in self.envs]
        return [env.render() for env in self.envs]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Attribute ``attr_name`` of the arenas ``indices`` (all by default)."""
        return [getattr(self.envs[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set attribute ``attr_name`` of the arenas ``indices`` (all by default) to ``value``."""
        for i in self._get_indices(indices):
            setattr(self.envs[i], attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        """Call method ``method_name`` of the arenas ``indices`` (all by default).

        ``"reset"`` and ``"step"`` also restart or advance the env's episode bookkeeping (time
        limit, ``info["episode"]``), as ``Monitor`` and ``TimeLimit`` do in a ``DummyVecEnv``;
        like there, the observations that the next :meth:`step_wait` returns are unaffected
        by a reset made this way.
        """
        targets = self._get_indices(indices)
        if method_name == "reset":
            return [self._reset_env(i, *method_args, **method_kwargs) for i in targets]
        if method_name == "step":
            return [self._step_env(i, *method_args, **method_kwargs) for i in targets]
        return [getattr(self.envs[i], method_name)(*method_args, **method_kwargs) for i in targets]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        """Whether the envs are wrapped in ``wrapper_class``, as if each were ``Monitor(env)``.

        This VecEnv writes ``Monitor``'s ``info["episode"]``, so it answers True for SB3's
        :class:`~stable_baselines3.common.monitor.Monitor` (and for its base classes, as
        ``isinstance`` does) and False for every other class, ``TimeLimit`` included: the
        arenas carry no gymnasium wrapper. SB3's ``evaluate_policy`` thus reads the episode
        returns from ``info["episode"]``, and ``VecMonitor`` warns that a Monitor is there.
        """
        wrapped = issubclass(Monitor, wrapper_class)
        return [wrapped for _ in self._get_indices(indices)]


def make_pusher_vec_env(
    n_envs: int = 1,
    seed: int | None = None,
    env_kwargs: dict[str, Any] | None = None,
    max_episode_steps: int = 100,
) -> PusherVecEnv:
    """A :class:`PusherVecEnv`, made as ``make_vec_env(ENV_ID, n_envs, seed, env_kwargs=...)``.

    As ``make_vec_env`` does for an env id, it sets ``render_mode="rgb_array"`` unless
    ``env_kwargs`` names a ``render_mode`` (rendering costs nothing until ``render()``).

    :param n_envs: number of arenas.
    :param seed: seed of env 0 (env ``i`` gets ``seed + i``) at the first reset and of the
        action spaces.
    :param env_kwargs: keyword arguments of each :class:`ObjectPusherEnv`.
    :param max_episode_steps: steps after which an episode is truncated.

    >>> make_pusher_vec_env(4, seed=0).render_mode
    'rgb_array'
    """
    kwargs: dict[str, Any] = {"render_mode": "rgb_array"}
    kwargs.update(env_kwargs or {})
    return PusherVecEnv(n_envs, env_kwargs=kwargs, max_episode_steps=max_episode_steps, seed=seed)


def _check_count(name: str, value: int) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be an int >= 1, got {value!r}")
