"""Works with: PPO, A2C, TRPO x 1 or 8 envs x DummyVecEnv or SubprocVecEnv x with or without
VecNormalize and VecMonitor (every combination, tiny budgets)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from sb3_contrib import TRPO
from stable_baselines3 import A2C, PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor, VecNormalize
from toy_envs import CounterEnv

from sb3_latent_bonus import VAERetrainCallback, VecLatentEntropyBonus

N_STEPS = 10  # two episodes of CounterEnv(length=5) per env and rollout
ALGOS = [
    pytest.param(PPO, {"batch_size": 10, "n_epochs": 1}, id="PPO"),
    pytest.param(A2C, {}, id="A2C"),
    pytest.param(TRPO, {"batch_size": 10, "n_critic_updates": 1}, id="TRPO"),
]
VEC_CLASSES = [
    pytest.param(DummyVecEnv, {}, id="Dummy"),
    pytest.param(SubprocVecEnv, {"start_method": "fork"}, id="Subproc"),
]


@pytest.mark.parametrize(("algo_cls", "algo_kwargs"), ALGOS)
@pytest.mark.parametrize("n_envs", [1, 8])
@pytest.mark.parametrize(("vec_cls", "vec_kwargs"), VEC_CLASSES)
@pytest.mark.parametrize("vec_normalize", [False, True], ids=["raw", "VecNormalize"])
@pytest.mark.parametrize("vec_monitor", [False, True], ids=["Monitor", "VecMonitor"])
def test_bonus_trains_with(
    algo_cls: type,
    algo_kwargs: dict[str, Any],
    n_envs: int,
    vec_cls: type,
    vec_kwargs: dict[str, Any],
    vec_normalize: bool,
    vec_monitor: bool,
) -> None:
    if vec_monitor:
        venv: Any = vec_cls([CounterEnv] * n_envs, **vec_kwargs)
        bonus = VecLatentEntropyBonus(venv, encoder=slice(0, 1), beta=1.0)
        venv = VecMonitor(bonus)
    else:
        venv = make_vec_env(CounterEnv, n_envs=n_envs, vec_env_cls=vec_cls, vec_env_kwargs=vec_kwargs)
        venv = bonus = VecLatentEntropyBonus(venv, encoder=slice(0, 1), beta=1.0)
    if vec_normalize:
        venv = VecNormalize(venv)
    try:
        algo = algo_cls("MlpPolicy", venv, n_steps=N_STEPS, seed=0, device="cpu", **algo_kwargs)
        algo.learn(3 * N_STEPS * n_envs, callback=VAERetrainCallback())
        model = bonus.bonus_model
        assert bonus.deferred  # on-policy: scored per rollout in one batch
        assert model.iteration == 3
        assert model.density.n_fits == 3
        # The last rollout was scored by a fitted VAE: bonus in the buffer, task return in the logs.
        assert np.abs(algo.rollout_buffer.rewards).max() > 0
        returns = [ep["r"] for ep in algo.ep_info_buffer]
        assert len(returns) == 6 * n_envs and set(returns) == {1.0}
    finally:
        venv.close()
