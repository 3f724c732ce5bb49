from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from sb3_latent_bonus.bonus import BonusModel, _Reservoir, load_bonus_file, save_bonus_file
from sb3_latent_bonus.episodes import SuccessGate
from sb3_latent_bonus.features import IdentityFeatures, SliceFeatures, feature_map_from_dict
from sb3_latent_bonus.serialization import FormatError


def _fitted_model(**kwargs: object) -> BonusModel:
    model = BonusModel(SliceFeatures([0, 1]), **kwargs)  # type: ignore[arg-type]
    rng = np.random.default_rng(0)
    model.bonus(rng.normal(0, 0.3, size=(512, 3)))
    model.fit()
    return model


def test_bonus_is_zero_before_the_first_refit_and_latents_are_recorded() -> None:
    model = BonusModel(SliceFeatures([1]))
    weighted = model.bonus(np.array([[0.0, 1.0], [0.0, 2.0]]))
    np.testing.assert_array_equal(weighted, [0.0, 0.0])
    assert model.n_pending == 2
    assert model.pop_stats() == {
        "bonus/beta": 0.1,
        "bonus/iteration": 0.0,
        "bonus/normalizer_std": 1.0,
        "bonus/on": 1.0,
        "bonus/mean": 0.0,
        "bonus/std": 0.0,
        "bonus/raw_mean": 0.0,
    }


def test_bonus_is_beta_times_neg_elbo_over_the_normaliser_std() -> None:
    model = _fitted_model(beta=0.3)
    obs = np.array([[0.1, 0.2, 9.0], [1.5, -1.0, 9.0]])
    model.pop_stats()
    weighted = model.bonus(obs)
    expected_raw = model.density.neg_elbo(obs[:, :2])
    np.testing.assert_allclose(weighted, 0.3 * expected_raw / model.normalizer_std, rtol=1e-15)
    stats = model.pop_stats()
    assert stats["bonus/mean"] == pytest.approx(weighted.mean(), rel=1e-12)
    assert stats["bonus/std"] == pytest.approx(weighted.std(), rel=1e-9)
    assert stats["bonus/raw_mean"] == pytest.approx(expected_raw.mean(), rel=1e-12)
    unnormalised = _fitted_model(beta=0.3, normalize=False)
    w2 = unnormalised.bonus(obs)
    np.testing.assert_allclose(w2, 0.3 * unnormalised.density.neg_elbo(obs[:, :2]), rtol=1e-15)


def test_normaliser_holds_the_std_of_each_refits_neg_elbo() -> None:
    model = BonusModel(SliceFeatures([0, 1]))
    rng = np.random.default_rng(0)
    seen = []
    for _ in range(3):
        obs = rng.normal(0, 0.3, size=(256, 2))
        model.bonus(obs)
        model.fit()
        seen.append(model.density.neg_elbo(obs.astype(np.float32)))
    allv = np.concatenate(seen)
    assert model.normalizer.mean == pytest.approx(allv.mean(), rel=1e-6)
    assert model.normalizer.var == pytest.approx(allv.var(), rel=1e-6)


def test_fit_uses_the_recorded_latents_and_clears_them() -> None:
    model = BonusModel(SliceFeatures([0, 1]), max_pending=300)
    for _ in range(4):
        model.bonus(np.ones((100, 2)))
    assert model.n_pending == 300  # the oldest batch was dropped
    result = model.fit()
    assert result is not None and result.n_latents == 300 and result.iteration == 1
    assert model.n_pending == 0
    assert model.fit() is None


def test_freeze_records_nothing_and_keeps_statistics() -> None:
    model = _fitted_model()
    before = (float(model.normalizer.mean), float(model.normalizer.var), model.normalizer.count)
    model.training = False
    model.pop_stats()
    weighted = model.bonus(np.ones((5, 3)))
    assert np.all(weighted != 0)  # the bonus is still given
    assert model.n_pending == 0
    assert "bonus/mean" not in model.pop_stats()
    assert model.fit() is None
    assert (float(model.normalizer.mean), float(model.normalizer.var), model.normalizer.count) == before
    assert model.iteration == 1


def test_pure_exploration_drops_the_task_reward() -> None:
    assert BonusModel(IdentityFeatures(2), pure_exploration=True).reward(5.0, 0.25) == 0.25
    assert BonusModel(IdentityFeatures(2)).reward(5.0, 0.25) == 5.25


def test_switch_off_zeroes_beta_for_good() -> None:
    model = BonusModel(IdentityFeatures(2), beta=0.5)
    assert model.beta == 0.5
    model.switch_off()
    assert model.beta == 0.0 and model.pop_stats()["bonus/on"] == 0.0


def test_warns_once_when_never_refit() -> None:
    model = BonusModel(IdentityFeatures(2), refit_warning_steps=10)
    with pytest.warns(UserWarning, match="VAERetrainCallback"):
        for _ in range(6):
            model.bonus(np.zeros((3, 2)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model.bonus(np.zeros((3, 2)))


def test_nan_observations_raise_instead_of_a_nan_bonus() -> None:
    model = _fitted_model()
    with pytest.raises(ValueError, match="observation contains NaN or inf"):
        model.bonus(np.array([[0.0, np.nan, 0.0]]))


def test_save_load_round_trip_gives_the_same_bonus(tmp_path: object) -> None:
    model = _fitted_model(beta={"type": "inverse_power", "beta": 0.2, "d": 0.5})
    path = model.save("bonus.pt")
    loaded = BonusModel.load(path)
    obs = np.random.default_rng(1).normal(size=(10, 3))
    np.testing.assert_array_equal(model.bonus(obs), loaded.bonus(obs))
    assert loaded.iteration == model.iteration == 1
    assert loaded.schedule.to_dict() == model.schedule.to_dict()
    assert loaded.state_dict()["normalizer"] == model.state_dict()["normalizer"]
    model.fit()
    loaded.fit()
    np.testing.assert_array_equal(model.bonus(obs), loaded.bonus(obs))


def test_bonus_file_keeps_the_success_gate(tmp_path: object) -> None:
    gate = SuccessGate(0.5, window=3)
    for s in (True, False):
        gate.record(s)
    save_bonus_file("b.pt", _fitted_model(), gate)
    model, loaded = load_bonus_file("b.pt")
    assert loaded is not None
    assert loaded.to_dict() == {"threshold": 0.5, "window": 3, "anneal": False, "successes": [True, False]}
    assert model.iteration == 1
    assert load_bonus_file(_fitted_model().save("plain.pt"))[1] is None


def test_format_1_files_still_load_with_their_gate(tmp_path: object) -> None:
    from sb3_latent_bonus.serialization import save_state

    state = _fitted_model().state_dict()
    state.update(success_threshold=0.1, success_window=100, successes=[True])
    save_state("v1.pt", "bonus_model", 1, {"state": state})
    model, gate = load_bonus_file("v1.pt")
    assert model.iteration == 1
    assert gate is not None
    assert gate.to_dict() == {"threshold": 0.1, "window": 100, "anneal": False, "successes": [True]}


def test_load_refuses_files_that_are_not_ours(tmp_path: object) -> None:
    import torch

    from sb3_latent_bonus.serialization import save_state

    torch.save({"weights": torch.zeros(2)}, "other.pt")
    with pytest.raises(FormatError, match="not a bonus_model file"):
        BonusModel.load("other.pt")
    save_state("future.pt", "bonus_model", 99, {"state": {}})
    with pytest.raises(FormatError, match="format version 99"):
        BonusModel.load("future.pt")
    with open("text.pt", "w") as f:
        f.write("hello")
    with pytest.raises(FormatError, match="not a bonus_model file"):
        BonusModel.load("text.pt")
    with pytest.raises(FileNotFoundError, match=r"missing\.pt"):
        BonusModel.load("missing.pt")


def test_feature_maps_round_trip_and_check_spaces() -> None:
    import gymnasium as gym

    for fm in (SliceFeatures(slice(0, 2), obs_dim=4), IdentityFeatures(3)):
        assert feature_map_from_dict(fm.to_dict()).to_dict() == fm.to_dict()
    with pytest.raises(ValueError, match="built for observations of size 4, but the env's observations have size 3"):
        SliceFeatures([0], obs_dim=4).check_observation_space(gym.spaces.Box(-1, 1, (3,)))
    with pytest.raises(ValueError, match="flat Box observation spaces only"):
        IdentityFeatures().check_observation_space(gym.spaces.Discrete(3))
    with pytest.raises(ValueError, match="indices go up to 5"):
        SliceFeatures([5]).check_observation_space(gym.spaces.Box(-1, 1, (3,)))
    with pytest.raises(ValueError, match="unknown feature map kind"):
        feature_map_from_dict({"kind": "magic"})


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"beta": -1.0}, "beta"),
        ({"max_pending": 0}, "max_pending"),
        ({"history": -1}, "history must be an int >= 0"),
        ({"history": 2.5}, "history must be an int >= 0"),
    ],
)
def test_bad_bonus_arguments_name_the_parameter(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        BonusModel(IdentityFeatures(2), **kwargs)
    with pytest.raises(ValueError, match="feature_map must be a FeatureMap"):
        BonusModel("o_0")  # type: ignore[arg-type]


def test_refit_normaliser_uses_the_last_refits_spread_only() -> None:
    rng = np.random.default_rng(3)
    running, refit = _fitted_model(), _fitted_model(normalize="refit")
    second = rng.normal(0, 0.05, size=(256, 3))  # a much narrower second rollout
    for model in (running, refit):
        model.bonus(second)
        model.fit()
    expected = float(np.std(refit.density.neg_elbo(second[:, :2])))
    assert refit.normalizer_std == pytest.approx(expected, rel=1e-4)
    assert running.normalizer.count > refit.normalizer.count  # the running one pooled both refits
    again = BonusModel.from_state_dict(refit.state_dict())
    assert again.normalize_mode == "refit"
    np.testing.assert_array_equal(again.bonus(second), refit.bonus(second))
    assert BonusModel.from_state_dict(_fitted_model(normalize=False).state_dict()).normalize is False


def test_bad_normalize_names_the_parameter() -> None:
    with pytest.raises(ValueError, match="normalize must be True, False, 'running' or 'refit'"):
        BonusModel(SliceFeatures([0]), normalize="per-step")


@pytest.mark.parametrize("density", ["vae", "rnd"])
def test_a_bonus_file_with_nan_weights_is_refused_on_load(density: str, tmp_path: object) -> None:
    import torch

    model = _fitted_model(density=density)
    state = model.state_dict()
    key = "encoder" if density == "vae" else "predictor"
    state["density"][key][0][0, 0] = torch.nan
    with pytest.raises(ValueError, match="weights contain NaN or inf: the bonus file is corrupt"):
        BonusModel.from_state_dict(state)
    state = _fitted_model().state_dict()
    state["normalizer"]["var"] = float("nan")
    with pytest.raises(ValueError, match="normaliser holds NaN or inf"):
        BonusModel.from_state_dict(state)


def test_observations_of_the_wrong_size_or_type_get_a_clear_error() -> None:
    model = _fitted_model()  # SliceFeatures([0, 1]) over 3-value observations (obs_dim unknown)
    with pytest.raises(ValueError, match="observations must be numeric arrays, got dtype <U1"):
        model.bonus(np.array([["a", "b", "c"]]))
    with pytest.raises(ValueError, match="observations must be numeric arrays, got dtype object"):
        model.bonus(np.array([[None, 1.0, 2.0]], dtype=object))
    sized = BonusModel(IdentityFeatures(18))
    with pytest.raises(ValueError, match=r"observations have shape \(16,\) but IdentityFeatures reads 18 values"):
        sized.bonus(np.zeros((4, 16)))


def test_robust_normalisation_survives_a_huge_finite_observation() -> None:
    rng = np.random.default_rng(0)
    plain, robust = _fitted_model(), _fitted_model(bonus_clip=10.0)
    rollout = rng.normal(0, 0.3, size=(500, 3))
    rollout[::100, 0] = 1e30  # once per 100-step episode
    plain.bonus(rollout)
    with pytest.warns(UserWarning, match=r"robust standard deviations from the median .* Pass bonus_clip=10"):
        plain.fit()
    robust.bonus(rollout)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # robust normalisation: no warning
        robust.fit()
    assert plain.normalizer_std > 1e50  # the plain normaliser is ruined for good (and it said so)
    assert robust.normalizer_std < 1e3
    normal = rng.normal(0, 0.3, size=(8, 3))
    assert np.abs(plain.bonus(normal)).max() < 1e-40  # every later bonus about 0
    assert np.abs(robust.bonus(normal)).max() > 1e-4
    weighted = robust.bonus(rollout[:1])  # the huge observation itself: capped at mean + 10 std
    cap = 0.1 * (float(robust.normalizer.mean) + 10 * robust.normalizer_std) / robust.normalizer_std
    assert weighted[0] == pytest.approx(cap)
    assert BonusModel.from_state_dict(robust.state_dict()).bonus_clip == 10.0
    with pytest.raises(ValueError, match="bonus_clip must be a number > 0 or None"):
        BonusModel(SliceFeatures([0]), bonus_clip=0)


@pytest.mark.parametrize("density", ["vae", "rnd", "re3"])
def test_a_bonus_saved_mid_rollout_continues_bit_identically(density: str, tmp_path: object) -> None:
    rng = np.random.default_rng(0)
    batches = [rng.normal(0, 0.3, size=(16, 3)) for _ in range(9)]
    model = BonusModel(IdentityFeatures(3), density=density, normalize="refit")
    for b in batches[:3]:
        model.bonus(b)
    model.fit()
    for b in batches[3:5]:
        model.bonus(b)  # mid-rollout: 32 latents wait for the next refit
    model.save("mid.pt")
    resumed = BonusModel.load("mid.pt")
    assert resumed.n_pending == model.n_pending == 32
    for b in batches[5:7]:
        np.testing.assert_array_equal(model.bonus(b), resumed.bonus(b))
    first, again = model.fit(), resumed.fit()
    assert first is not None and again is not None
    assert (first.n_latents, first.iteration) == (again.n_latents, again.iteration) == (64, 2)
    assert first.loss == again.loss or (np.isnan(first.loss) and np.isnan(again.loss))
    assert model.normalizer_std == resumed.normalizer_std
    for b in batches[7:]:
        np.testing.assert_array_equal(model.bonus(b), resumed.bonus(b))


def test_without_a_callback_the_warning_comes_after_one_default_rollout() -> None:
    model = BonusModel(IdentityFeatures(2))
    model.bonus(np.zeros((2048, 2)))
    with pytest.warns(UserWarning, match="without a VAE refit; add sb3_latent_bonus.VAERetrainCallback"):
        model.bonus(np.zeros((8, 2)))  # 2,056 > 2,048: one rollout of SB3's default length
    attached = BonusModel(IdentityFeatures(2))
    attached.refit_attached = True  # what VAERetrainCallback does to the models it refits
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        attached.bonus(np.zeros((20_000, 2)))  # long rollouts are fine while a callback refits


def test_ordinary_refits_do_not_warn_of_outliers() -> None:
    rng = np.random.default_rng(1)
    model = _fitted_model()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(3):
            model.bonus(rng.standard_t(2, size=(500, 3)))  # heavy tails, but no absurd value
            model.fit()


def test_near_constant_scores_with_one_rare_state_do_not_warn() -> None:
    """Most of a rollout at one latent (an object that never moved) and one far but real state."""
    model = _fitted_model()
    rollout = np.zeros((500, 3))
    rollout[7] = [3.0, -2.0, 1.0]
    model.bonus(rollout)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model.fit()


def test_the_history_reservoir_is_algorithm_r_drawn_from_the_latents_seen() -> None:
    rng = np.random.default_rng(0)
    batches = [rng.normal(size=(n, 2)).astype(np.float32) for n in (3, 4, 6, 5)]
    reservoir = _Reservoir(5)
    reservoir.add(batches[0])
    np.testing.assert_array_equal(reservoir.data, batches[0])
    # the sequential algorithm: latent number t (t > capacity) replaces slot j ~ U{0..t-1} if j < capacity
    expected = np.concatenate([batches[0], batches[1][:2]])
    seen = 5
    for z in (batches[1][2:], *batches[2:]):
        slots = np.random.default_rng(seen).integers(0, seen + np.arange(1, len(z) + 1))
        for latent, slot in zip(z, slots):
            seen += 1
            if slot < 5:
                expected[slot] = latent
    for z in batches[1:]:
        reservoir.add(z)
    assert reservoir.n_seen == seen == 18
    np.testing.assert_array_equal(reservoir.data, expected)
    empty = _Reservoir(0)
    empty.add(batches[0])
    assert empty.data.size == 0 and empty.n_seen == 0


def test_the_history_reservoir_samples_every_rollout_alike() -> None:
    reservoir = _Reservoir(1000)
    for rollout in range(10):
        reservoir.add(np.full((1000, 1), rollout, np.float32))
    counts = np.bincount(reservoir.data[:, 0].astype(int), minlength=10)
    assert counts.sum() == 1000
    assert counts.min() > 60 and counts.max() < 140  # about 100 each; a FIFO would keep rollout 9 only


class _RecordingDensity:
    """A novelty model that remembers what it was fitted on (and scores every latent 1)."""

    kind = "recording"

    def __init__(self) -> None:
        self.n_fits = 0
        self.fitted: list[np.ndarray] = []

    def fit(self, z: np.ndarray) -> float:
        self.n_fits += 1
        self.fitted.append(np.array(z))
        return 0.0

    def score(self, z: np.ndarray) -> np.ndarray:
        return np.ones(len(z))

    def state_dict(self) -> dict:
        return {}


def test_history_refits_on_the_latest_rollout_and_a_sample_of_earlier_ones() -> None:
    density = _RecordingDensity()
    model = BonusModel(IdentityFeatures(1), density=density, history=4)
    rollouts = [np.arange(3.0 * k, 3.0 * k + 3).reshape(3, 1) for k in range(3)]
    for rollout in rollouts:
        model.bonus(rollout)
        model.fit()
    first, second, third = (f[:, 0].tolist() for f in density.fitted)
    assert first == [0.0, 1.0, 2.0]  # nothing earlier yet
    assert second == [3.0, 4.0, 5.0, 0.0, 1.0, 2.0]  # the latest first, then the reservoir
    assert third[:3] == [6.0, 7.0, 8.0] and len(third) == 7
    assert set(third[3:]) <= {0.0, 1.0, 2.0, 3.0, 4.0, 5.0}
    plain = _RecordingDensity()
    without = BonusModel(IdentityFeatures(1), density=plain)
    for rollout in rollouts:
        without.bonus(rollout)
        without.fit()
    assert [f[:, 0].tolist() for f in plain.fitted] == [r[:, 0].tolist() for r in rollouts]


def test_a_bonus_with_history_resumes_bit_identically(tmp_path: object) -> None:
    rng = np.random.default_rng(1)
    batches = [rng.normal(0, 0.3, size=(64, 2)) for _ in range(6)]
    model = BonusModel(IdentityFeatures(2), history=100)
    for b in batches[:3]:
        model.bonus(b)
        model.fit()
    resumed = BonusModel.load(model.save(Path(str(tmp_path)) / "history.pt"))
    assert resumed.history == 100 and resumed._history.n_seen == 192
    np.testing.assert_array_equal(resumed._history.data, model._history.data)
    for b in batches[3:]:
        np.testing.assert_array_equal(model.bonus(b), resumed.bonus(b))
        model.fit()
        resumed.fit()
    np.testing.assert_array_equal(model.bonus(batches[0]), resumed.bonus(batches[0]))
