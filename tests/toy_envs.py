"""Tiny deterministic envs whose rewards and observations tests can predict exactly."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


class CounterEnv(gym.Env[np.ndarray, np.ndarray]):
    """obs = [t / 10, offset]; reward 1 at t == rewarded_step, else 0; truncated at length.

    The action is ignored, so every trajectory is known in advance.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012

    def __init__(self, length: int = 5, rewarded_step: int = 3, offset: float = 0.5) -> None:
        self.length = length
        self.rewarded_step = rewarded_step
        self.offset = offset
        self.observation_space = gym.spaces.Box(-10.0, 10.0, (2,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.t = 0

    def _obs(self) -> np.ndarray:
        return np.array([self.t / 10.0, self.offset], dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.t = 0
        return self._obs(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        self.t += 1
        reward = 1.0 if self.t == self.rewarded_step else 0.0
        return self._obs(), reward, False, self.t >= self.length, {"is_success": reward > 0}


class BoxActionsEnv(CounterEnv):
    """A CounterEnv (length 1000) whose ignored action lies in another box."""

    def __init__(self, low: float, high: float, shape: tuple[int, ...]) -> None:
        super().__init__(length=1000)
        self.action_space = gym.spaces.Box(low, high, shape, np.float32)


class NaNEnv(CounterEnv):
    """A CounterEnv whose second step returns NaN."""

    def _obs(self) -> np.ndarray:
        obs = super()._obs()
        if self.t == 2:
            obs[0] = np.nan
        return obs


class DictEnv(gym.Env[dict, np.ndarray]):
    """An env with a Dict observation space (not supported without a matching feature map)."""

    def __init__(self) -> None:
        self.observation_space = gym.spaces.Dict({"a": gym.spaces.Box(-1, 1, (2,), np.float32)})
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        return {"a": np.zeros(2, np.float32)}, {}

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        return {"a": np.zeros(2, np.float32)}, 0.0, False, False, {}


class NaNRewardEnv(CounterEnv):
    """A CounterEnv whose rewarded step returns a NaN reward."""

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = super().step(action)
        return obs, (float("nan") if reward > 0 else reward), terminated, truncated, info


class ShortObsEnv(CounterEnv):
    """A CounterEnv whose observations are one value shorter than its declared space."""

    def _obs(self) -> np.ndarray:
        return super()._obs()[:1]


class CrashEnv(CounterEnv):
    """A CounterEnv whose process dies at its second step (a worker crash, not an exception)."""

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        if self.t == 1:
            import os

            os._exit(3)
        return super().step(action)


class DictCounterEnv(gym.Env[dict, np.ndarray]):
    """CounterEnv's episodes with a Dict observation ``{"t": [t / 10]}``."""

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012

    def __init__(self, length: int = 5, rewarded_step: int = 3) -> None:
        self.inner = CounterEnv(length, rewarded_step)
        self.observation_space = gym.spaces.Dict({"t": gym.spaces.Box(-10.0, 10.0, (1,), np.float32)})
        self.action_space = self.inner.action_space

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        obs, info = self.inner.reset(seed=seed)
        return {"t": obs[:1]}, info

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.inner.step(action)
        return {"t": obs[:1]}, reward, terminated, truncated, info
