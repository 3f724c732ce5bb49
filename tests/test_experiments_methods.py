from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env

import sb3_latent_bonus as slb
from sb3_latent_bonus.callbacks import ActionEntropyBonusCallback, VAERetrainCallback
from sb3_latent_bonus.envs import PusherLayout
from sb3_latent_bonus.experiments.methods import METHODS, get_method
from sb3_latent_bonus.features import IdentityFeatures, SliceFeatures


def _venv() -> object:
    return make_vec_env(slb.ENV_ID, n_envs=2, seed=0, env_kwargs={"task_id": 1_000_000})


def test_the_table_holds_the_papers_five_methods_then_rnd_and_re3() -> None:
    assert list(METHODS) == ["latent", "oracle", "full", "action_entropy", "none", "rnd", "re3"]
    assert [m.name for m in METHODS.values() if m.state_bonus] == ["latent", "oracle", "full", "rnd", "re3"]
    assert [m.density for m in METHODS.values() if m.state_bonus] == ["vae", "vae", "vae", "rnd", "re3"]
    assert [m.name for m in METHODS.values() if m.needs_encoder] == ["latent"]


def test_state_bonus_rows_differ_only_in_the_feature_map() -> None:
    layout = PusherLayout(7, object_of_interest=2)
    oracle = get_method("oracle").apply(_venv(), layout, beta=0.3, success_threshold=0.2)
    full = get_method("full").apply(_venv(), layout, beta=0.3, success_threshold=0.2)
    for setup in (oracle, full):
        assert isinstance(setup.venv, slb.VecLatentEntropyBonus) and setup.algo_kwargs == {}
        assert [type(c) for c in setup.callbacks] == [VAERetrainCallback]
        assert setup.venv.bonus_model.beta == 0.3 and setup.venv.success_gate.threshold == 0.2
    fm = oracle.venv.bonus_model.feature_map
    assert isinstance(fm, SliceFeatures) and fm.indices.tolist() == [4, 5]  # the layout's object of interest
    assert isinstance(full.venv.bonus_model.feature_map, IdentityFeatures)


def test_rnd_and_re3_rows_change_only_the_novelty_model() -> None:
    for name in ("rnd", "re3"):
        setup = get_method(name).apply(_venv(), PusherLayout(), beta=0.3)
        model = setup.venv.bonus_model
        assert isinstance(model.feature_map, IdentityFeatures) and model.density_kind == name
        assert [type(c) for c in setup.callbacks] == [VAERetrainCallback] and model.beta == 0.3


def test_action_entropy_is_a_reward_bonus_for_every_algorithm() -> None:
    setup = get_method("action_entropy").apply(_venv(), PusherLayout(), entropy_beta=0.05)
    assert setup.algo_kwargs == {}  # never PPO's ent_coef
    (callback,) = setup.callbacks
    assert isinstance(callback, ActionEntropyBonusCallback) and callback.beta == 0.05 and not callback.bounded
    (bounded,) = get_method("action_entropy").apply(_venv(), PusherLayout(), entropy_bounded=True).callbacks
    assert isinstance(bounded, ActionEntropyBonusCallback) and bounded.bounded
    none = get_method("none").apply(_venv(), PusherLayout())
    assert none.callbacks == [] and none.algo_kwargs == {} and not isinstance(none.venv, slb.VecLatentEntropyBonus)


def test_unknown_and_incomplete_methods_are_refused() -> None:
    with pytest.raises(ValueError, match=r"method must be one of \['latent', 'oracle'"):
        get_method("ngu")
    with pytest.raises(ValueError, match="needs encoder=PATH"):
        get_method("latent").apply(_venv(), PusherLayout())


@pytest.mark.parametrize("algo", ["ppo", "trpo"])
def test_the_action_entropy_bonus_is_logged_like_the_state_bonuses(algo: str) -> None:
    from sb3_contrib import TRPO
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import configure

    model = (
        PPO("MlpPolicy", _venv(), n_steps=32, batch_size=64, seed=0, device="cpu")
        if algo == "ppo"
        else TRPO("MlpPolicy", _venv(), n_steps=32, seed=0, device="cpu")
    )
    model.set_logger(configure(None, []))
    seen: dict[str, float] = {}
    callback = ActionEntropyBonusCallback(0.5)
    original = model.logger.record

    def record(key: str, value: object, exclude: object = None) -> None:
        if key.startswith("bonus/"):
            seen[key] = float(value)  # type: ignore[arg-type]
        original(key, value, exclude)  # type: ignore[arg-type]

    model.logger.record = record  # type: ignore[method-assign]
    model.learn(64, callback=callback)
    assert set(seen) == {"bonus/beta", "bonus/mean", "bonus/std", "bonus/raw_mean"}
    assert seen["bonus/beta"] == 0.5
    assert seen["bonus/mean"] == pytest.approx(0.5 * seen["bonus/raw_mean"], rel=1e-6)
    assert np.isfinite(seen["bonus/std"])
