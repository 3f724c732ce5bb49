from __future__ import annotations

import contextlib
from typing import Any

import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize
from toy_envs import CounterEnv, DictEnv, NaNEnv

from sb3_latent_bonus import (
    BonusModel,
    IdentityFeatures,
    LatentEntropyBonusWrapper,
    SliceFeatures,
    VAERetrainCallback,
    VecLatentEntropyBonus,
)


def _fitted(fm: Any = None, **kwargs: Any) -> BonusModel:
    model = BonusModel(fm or IdentityFeatures(2), **kwargs)
    rng = np.random.default_rng(0)
    model.bonus(np.column_stack([rng.uniform(0, 0.5, 256), np.full(256, 0.5)]))
    model.fit()
    return model


def test_gym_wrapper_bonus_is_beta_times_neg_elbo_of_the_produced_observation() -> None:
    model = _fitted(beta=0.2)
    env = LatentEntropyBonusWrapper(CounterEnv(), bonus_model=model)
    env.reset(seed=0)
    for t in range(1, 5):
        std = model.normalizer_std
        obs, reward, _, _, info = env.step(np.zeros(1, np.float32))
        expected = 0.2 * model.density.neg_elbo(obs[None].astype(np.float64))[0] / std
        assert info["exploration_bonus"] == pytest.approx(expected, rel=1e-12)
        assert info["extrinsic_reward"] == (1.0 if t == 3 else 0.0)  # untouched task reward
        assert reward == pytest.approx(info["extrinsic_reward"] + expected, rel=1e-12)


def test_gym_wrapper_puts_a_monitor_inside_so_returns_stay_extrinsic() -> None:
    env = LatentEntropyBonusWrapper(CounterEnv(length=5), bonus_model=_fitted(beta=5.0))
    assert isinstance(env.env, Monitor)
    env.reset(seed=0)
    for _ in range(5):
        _, _reward, _, truncated, info = env.step(np.zeros(1, np.float32))
    assert truncated
    assert info["episode"]["r"] == 1.0  # the task return, though the rewards held the bonus
    assert info["extrinsic_episode"] == {"r": 1.0, "l": 5}
    assert LatentEntropyBonusWrapper(Monitor(CounterEnv()), beta=0.1).env.__class__ is Monitor


def test_vec_wrapper_uses_the_terminal_observation_at_episode_ends() -> None:
    model = _fitted(beta=1.0)
    venv = VecLatentEntropyBonus(DummyVecEnv([lambda: CounterEnv(length=3)]), bonus_model=model, scoring="step")
    venv.reset()
    for _ in range(3):
        obs, rewards, dones, infos = venv.step(np.zeros((1, 1), np.float32))
    assert dones[0]
    terminal = infos[0]["terminal_observation"]
    np.testing.assert_array_equal(terminal, np.float32([0.3, 0.5]))
    np.testing.assert_array_equal(obs[0], np.float32([0.0, 0.5]))  # the next episode's first observation
    std = model.normalizer_std
    expected = model.density.neg_elbo(terminal[None].astype(np.float64))[0] / std
    reset_bonus = model.density.neg_elbo(obs[:1].astype(np.float64))[0] / std
    assert abs(expected - reset_bonus) > 1e-3  # the two candidates differ, so the check means something
    assert infos[0]["exploration_bonus"] == pytest.approx(expected, rel=1e-6)
    assert infos[0]["extrinsic_reward"] == 1.0  # t == 3 is the rewarded step
    assert rewards[0] == pytest.approx(1.0 + expected, rel=1e-6)


def test_vec_wrapper_batches_all_envs_in_one_call() -> None:
    calls = []
    model = _fitted(beta=1.0)
    original = model.bonus

    def spy(obs: np.ndarray) -> Any:
        calls.append(obs.shape)
        return original(obs)

    model.bonus = spy  # type: ignore[method-assign]
    venv = VecLatentEntropyBonus(DummyVecEnv([CounterEnv] * 4), bonus_model=model, scoring="step")
    venv.reset()
    venv.step(np.zeros((4, 1), np.float32))
    assert calls == [(4, 2)]


def test_vec_wrapper_must_sit_below_vecnormalize() -> None:
    venv = VecNormalize(DummyVecEnv([CounterEnv]))
    with pytest.raises(ValueError, match=r"VecNormalize\(VecLatentEntropyBonus\(venv"):
        VecLatentEntropyBonus(venv, beta=0.1)


def test_unsupported_observation_spaces_are_named() -> None:
    with pytest.raises(ValueError, match="flatten a Dict space first"):
        VecLatentEntropyBonus(DummyVecEnv([DictEnv]), beta=0.1)
    with pytest.raises(ValueError, match=r"FlattenObservation\) and pick its parts"):
        LatentEntropyBonusWrapper(DictEnv(), beta=0.1)


def test_the_advice_for_dict_observations_works() -> None:
    from gymnasium.wrappers import FlattenObservation

    venv = VecLatentEntropyBonus(DummyVecEnv([lambda: FlattenObservation(DictEnv())]), encoder=[0, 1])
    PPO("MlpPolicy", venv, n_steps=16, batch_size=16, n_epochs=1, seed=0, device="cpu").learn(
        32, callback=VAERetrainCallback()
    )
    assert venv.bonus_model.iteration == 2


class _DictCounterEnv(CounterEnv):
    """CounterEnv's observation as a Dict: {"t": [t / 10], "image": a 3x3 image of t}."""

    def __init__(self) -> None:
        import gymnasium as gym

        super().__init__(length=6)
        self.observation_space = gym.spaces.Dict(
            {"t": gym.spaces.Box(-10, 10, (1,), np.float32), "image": gym.spaces.Box(0, 255, (3, 3), np.uint8)}
        )

    def _obs(self) -> dict:  # type: ignore[override]
        return {"t": np.array([self.t / 10.0], np.float32), "image": np.full((3, 3), self.t, np.uint8)}


def _dict_feature_map(seen: list) -> object:
    import gymnasium as gym

    from sb3_latent_bonus import FeatureMap

    class TAndMeanPixel(FeatureMap):
        kind = "t-and-mean-pixel"

        @property
        def output_dim(self) -> int:
            return 2

        def check_observation_space(self, space: gym.spaces.Space) -> None:
            if not (isinstance(space, gym.spaces.Dict) and set(space.spaces) == {"t", "image"}):
                raise ValueError(f"TAndMeanPixel reads Dict(t, image) observations, got {space}")

        def __call__(self, obs: dict) -> np.ndarray:
            seen.append({k: v.copy() for k, v in obs.items()})
            pixels = obs["image"].reshape(len(obs["image"]), -1).mean(1)
            return np.stack([obs["t"][:, 0], pixels / 10.0], axis=1).astype(np.float64)

        def to_dict(self) -> dict:
            return {"kind": self.kind}

    return TAndMeanPixel()


@pytest.mark.parametrize("scoring", ["auto", "step"])
def test_a_users_feature_map_reads_dict_observations(scoring: str) -> None:
    """Whole Dict batches reach the map, episode ends scored at their real last observation."""
    seen: list[dict] = []
    venv = VecLatentEntropyBonus(
        DummyVecEnv([_DictCounterEnv, _DictCounterEnv]), encoder=_dict_feature_map(seen), beta=1.0, scoring=scoring
    )
    PPO("MultiInputPolicy", venv, n_steps=12, batch_size=24, n_epochs=1, seed=0, device="cpu").learn(
        48, callback=VAERetrainCallback()
    )
    assert venv.bonus_model.iteration == 2
    if scoring == "auto":  # one batch per rollout: 12 steps x 2 envs
        assert [len(b["t"]) for b in seen] == [24, 24]
    ts = np.concatenate([b["t"][:, 0] for b in seen])
    images = np.concatenate([b["image"] for b in seen])
    assert set(np.round(ts * 10).astype(int)) == {1, 2, 3, 4, 5, 6}  # t = 6 is each episode's terminal step
    assert (images == np.round(ts * 10)[:, None, None]).all()  # image and t from the same step


def test_the_gym_wrapper_passes_dict_observations_to_the_map() -> None:
    seen: list[dict] = []
    env = LatentEntropyBonusWrapper(_DictCounterEnv(), encoder=_dict_feature_map(seen), beta=1.0)
    env.reset(seed=0)
    env.step(np.zeros(1, np.float32))
    assert seen[0]["t"].shape == (1, 1) and seen[0]["image"].shape == (1, 3, 3)


def test_dict_observations_of_the_wrong_shape_or_dtype_are_named_by_key() -> None:
    import gymnasium as gym

    dummy = DummyVecEnv([_DictCounterEnv])  # its envs return t of shape (1,); it now declares (2,)
    dummy.observation_space = gym.spaces.Dict(
        {"t": gym.spaces.Box(-10, 10, (2,), np.float32), "image": gym.spaces.Box(0, 255, (3, 3), np.uint8)}
    )
    venv = VecLatentEntropyBonus(dummy, encoder=_dict_feature_map([]), scoring="step")
    venv.reset()
    declared = r"observations\['t'\] of shape \(1,\), but their observation_space declares \(2,\)"
    with pytest.raises(ValueError, match=declared):
        venv.step(np.zeros((1, 1), np.float32))
    model = venv.bonus_model
    with pytest.raises(ValueError, match=r"observations\['image'\] must be numeric arrays, got dtype <U1"):
        model.bonus({"t": np.zeros((1, 1)), "image": np.array([["a"]])})
    with pytest.raises(ValueError, match=r"observation\['t'\] contains NaN or inf"):
        model.bonus({"t": np.full((1, 1), np.nan), "image": np.zeros((1, 3, 3))})


def test_a_users_feature_map_for_image_observations_gets_whole_images() -> None:
    import gymnasium as gym

    from sb3_latent_bonus import FeatureMap

    class ImageEnv(CounterEnv):
        def __init__(self) -> None:
            super().__init__(length=8)
            self.observation_space = gym.spaces.Box(0, 255, (4, 4, 1), np.uint8)

        def _obs(self) -> np.ndarray:
            return np.full((4, 4, 1), 10 * self.t, np.uint8)

    seen: list[tuple[int, ...]] = []

    class MeanPixel(FeatureMap):
        kind = "mean-pixel"

        @property
        def output_dim(self) -> int:
            return 1

        def check_observation_space(self, space: gym.spaces.Space) -> None:
            if not (isinstance(space, gym.spaces.Box) and space.shape == (4, 4, 1)):
                raise ValueError(f"MeanPixel reads 4x4 images, got {space}")

        def __call__(self, obs: np.ndarray) -> np.ndarray:
            seen.append(obs.shape)
            return obs.reshape(len(obs), -1).mean(1, keepdims=True) / 255.0

        def to_dict(self) -> dict:
            return {"kind": self.kind}

    with pytest.raises(ValueError, match="need a FeatureMap written for them: subclass"):
        VecLatentEntropyBonus(DummyVecEnv([ImageEnv]), encoder=None)
    venv = VecLatentEntropyBonus(DummyVecEnv([ImageEnv, ImageEnv]), encoder=MeanPixel(), beta=1.0)
    PPO("MlpPolicy", venv, n_steps=16, batch_size=32, n_epochs=1, seed=0, device="cpu").learn(
        64, callback=VAERetrainCallback()
    )
    assert venv.bonus_model.iteration == 2 and set(seen) == {(32, 4, 4, 1)}  # whole rollouts of whole images


def test_feature_map_for_another_observation_size_fails_at_wrap_time() -> None:
    with pytest.raises(ValueError, match="size 18, but the env's observations have size 2"):
        LatentEntropyBonusWrapper(CounterEnv(), encoder=SliceFeatures([0, 1], obs_dim=18))


def test_negative_beta_is_refused() -> None:
    with pytest.raises(ValueError, match="beta must be a finite number >= 0"):
        LatentEntropyBonusWrapper(CounterEnv(), beta=-0.1)


def test_nan_observations_raise() -> None:
    env = LatentEntropyBonusWrapper(NaNEnv(), beta=0.1)
    env.reset(seed=0)
    env.step(np.zeros(1, np.float32))
    with pytest.raises(ValueError, match="NaN or inf"):
        env.step(np.zeros(1, np.float32))


def test_encoder_argument_forms() -> None:
    assert isinstance(LatentEntropyBonusWrapper(CounterEnv()).bonus_model.feature_map, IdentityFeatures)
    fm = LatentEntropyBonusWrapper(CounterEnv(), encoder=slice(0, 1)).bonus_model.feature_map
    assert isinstance(fm, SliceFeatures) and fm.indices.tolist() == [0]
    with pytest.raises(ValueError, match="encoder must be"):
        LatentEntropyBonusWrapper(CounterEnv(), encoder=3.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="scoring must be one of"):
        VecLatentEntropyBonus(DummyVecEnv([CounterEnv]), scoring="sometimes")


def test_freeze_flag_on_the_wrappers() -> None:
    model = _fitted()
    env = LatentEntropyBonusWrapper(CounterEnv(), bonus_model=model)
    env.training = False
    env.reset(seed=0)
    env.step(np.zeros(1, np.float32))
    assert model.n_pending == 0 and not env.training


@pytest.mark.parametrize("scoring", ["rollout", "step"])
def test_rollout_k_is_scored_by_the_vae_fitted_on_rollout_k_minus_1(scoring: str) -> None:
    venv = VecLatentEntropyBonus(DummyVecEnv([lambda: CounterEnv(length=1000)] * 2), beta=0.5, scoring=scoring)
    model = venv.bonus_model
    snapshots: list[dict[str, Any]] = []
    rewards: list[np.ndarray] = []
    observations: list[np.ndarray] = []
    original_fit = model.fit

    def fit_spy() -> Any:
        # called by VAERetrainCallback after the rollout was scored: snapshot what scored it
        snapshots.append({"state": model.state_dict(), "fitted": model.density.n_fits > 0})
        rewards.append(algo.rollout_buffer.rewards.copy())
        observations.append(np.concatenate(list(model._pending._parts)))
        return original_fit()

    model.fit = fit_spy  # type: ignore[method-assign]
    algo = PPO("MlpPolicy", venv, n_steps=8, batch_size=16, n_epochs=1, seed=0, device="cpu")
    algo.learn(48, callback=VAERetrainCallback())
    assert len(snapshots) == 3 and model.iteration == 3
    for k in (0, 1, 2):
        before = BonusModel.from_state_dict(snapshots[k]["state"])
        z = observations[k].astype(np.float64)
        if k == 0:
            assert not snapshots[0]["fitted"]
            expected = np.zeros(len(z))  # no VAE before the first refit: no bonus
        else:
            expected = 0.5 * before.density.neg_elbo(z) / before.normalizer_std
        extrinsic = (np.round(z[:, 0] * 10) == 3).astype(np.float64)
        np.testing.assert_allclose(rewards[k].reshape(-1), (extrinsic + expected).astype(np.float32), rtol=1e-5)


def test_a_second_bonus_wrapper_is_refused() -> None:
    once = VecLatentEntropyBonus(DummyVecEnv([CounterEnv]), beta=0.1)
    with pytest.raises(ValueError, match=r"already has a bonus wrapper \(VecLatentEntropyBonus"):
        VecLatentEntropyBonus(once, beta=0.1)
    gym_once = LatentEntropyBonusWrapper(CounterEnv(), encoder=None)
    with pytest.raises(ValueError, match="already has a LatentEntropyBonusWrapper"):
        LatentEntropyBonusWrapper(gym_once, encoder=None)
    with pytest.raises(ValueError, match="LatentEntropyBonusWrapper inside its envs"):
        VecLatentEntropyBonus(DummyVecEnv([lambda: LatentEntropyBonusWrapper(CounterEnv(), encoder=None)]))


def test_non_finite_rewards_from_the_env_are_refused_by_both_wrappers() -> None:
    from toy_envs import NaNRewardEnv

    env = LatentEntropyBonusWrapper(NaNRewardEnv(), encoder=None)
    env.reset(seed=0)
    env.step(np.zeros(1))
    env.step(np.zeros(1))
    with pytest.raises(ValueError, match="non-finite reward"):
        env.step(np.zeros(1))  # the rewarded step (3)
    venv = VecLatentEntropyBonus(DummyVecEnv([NaNRewardEnv, CounterEnv]), encoder=None)
    venv.reset()
    for _ in range(2):
        venv.step(np.zeros((2, 1)))
    with pytest.raises(ValueError, match=r"non-finite reward \(nan\) at env 0"):
        venv.step(np.zeros((2, 1)))


def test_observations_shorter_than_the_declared_space_fail_at_the_first_step() -> None:
    from stable_baselines3.common.vec_env import VecEnvWrapper
    from toy_envs import ShortObsEnv

    class Short(VecEnvWrapper):  # a VecEnv that returns fewer values than it declares
        def reset(self) -> np.ndarray:
            return self.venv.reset()[:, :1]

        def step_wait(self) -> tuple:
            obs, rewards, dones, infos = self.venv.step_wait()
            return obs[:, :1], rewards, dones, infos

    venv = VecLatentEntropyBonus(Short(DummyVecEnv([CounterEnv])), encoder=None)
    venv.reset()
    with pytest.raises(ValueError, match=r"observations of shape \(1,\), but their observation_space declares \(2,\)"):
        venv.step(np.zeros((1, 1)))
    env = LatentEntropyBonusWrapper(ShortObsEnv(), encoder=None)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"observations have shape \(1,\) but IdentityFeatures reads 2 values"):
        env.step(np.zeros(1))


def test_a_crashed_subprocess_worker_surfaces_as_a_clear_error() -> None:
    from stable_baselines3.common.vec_env import SubprocVecEnv
    from toy_envs import CrashEnv

    venv = VecLatentEntropyBonus(SubprocVecEnv([CrashEnv, CounterEnv]), encoder=None)
    try:
        venv.reset()
        venv.step(np.zeros((2, 1)))
        with pytest.raises(RuntimeError, match="a worker process of SubprocVecEnv died while stepping"):
            venv.step(np.zeros((2, 1)))
    finally:
        with contextlib.suppress(EOFError, BrokenPipeError, ConnectionResetError, AttributeError):
            venv.close()
