from __future__ import annotations

import numpy as np
import pytest

from sb3_latent_bonus.bonus import BonusModel
from sb3_latent_bonus.episodes import EpisodeTracker, SuccessGate
from sb3_latent_bonus.features import IdentityFeatures


def test_gate_opens_only_on_a_full_window_at_the_threshold() -> None:
    gate = SuccessGate(0.5, window=4)
    assert [gate.record(s) for s in (True, True, False)] == [False, False, False]  # window not full yet
    assert gate.record(False) is True  # 2 of 4
    assert SuccessGate(None, window=1).record(True) is False  # no threshold: never


def test_gate_round_trips() -> None:
    gate = SuccessGate(0.25, window=3)
    for s in (True, False, False, True):
        gate.record(s)
    again = SuccessGate.from_dict(gate.to_dict())
    assert again.to_dict() == {"threshold": 0.25, "window": 3, "anneal": False, "successes": [False, False, True]}
    annealing = SuccessGate.from_dict({**gate.to_dict(), "anneal": True})
    assert annealing.anneal and annealing.scale() == 0.0  # 1 success in 3 is past 0.25


def test_annealing_gate_fades_the_bonus_linearly_then_switches_it_off() -> None:
    gate = SuccessGate(0.5, window=4, anneal=True)
    scales = []
    for s in (False, True, False, True):
        gate.record(s)
        scales.append(gate.scale())
    assert scales == [1.0, 0.5, 0.5, 0.0]
    assert SuccessGate(0.5, window=4).scale() == 1.0  # without anneal the bonus stays whole


def test_annealing_gate_sets_the_models_beta() -> None:
    model = BonusModel(IdentityFeatures(2), beta=0.2)
    tracker = EpisodeTracker(1, model, SuccessGate(0.5, window=4, anneal=True))
    tracker.step(np.array([1.0]))
    tracker.end(0, {})
    assert model.gate_scale == 0.5 and model.beta == pytest.approx(0.1)
    assert BonusModel.from_state_dict(model.state_dict()).beta == pytest.approx(0.1)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"threshold": None, "anneal": True}, "success_anneal=True needs a success_threshold"),
        ({"threshold": 0.1, "anneal": 1}, "success_anneal must be True or False"),
        ({"threshold": 1.5}, "success_threshold"),
        ({"threshold": 0.0}, "success_threshold"),
        ({"window": 0}, "success_window"),
    ],
)
def test_bad_gate_arguments_name_the_parameter(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        SuccessGate(**kwargs)


def test_tracker_writes_task_returns_and_switches_the_model_off() -> None:
    model = BonusModel(IdentityFeatures(2), beta=0.5)
    tracker = EpisodeTracker(2, model, SuccessGate(0.5, window=2))
    tracker.step(np.array([0.0, 0.25]))
    tracker.step(np.array([0.0, 0.5]))
    info: dict = {}
    tracker.end(1, info)
    assert info["extrinsic_episode"] == {"r": 0.75, "l": 2}
    assert model.beta == 0.5  # one episode: the window is not full
    tracker.step(np.array([0.0, 0.0]))
    tracker.end(0, {"is_success": False})
    assert model.switched_off and model.beta == 0.0  # 1 of 2 succeeded
    assert tracker.pop_stats() == {"bonus/extrinsic_ep_rew_mean": 0.375, "bonus/success_rate": 0.5}
    assert tracker.pop_stats() == {"bonus/success_rate": 0.5}  # returns are per rollout, the rate is not


def test_a_frozen_model_counts_no_episode() -> None:
    model = BonusModel(IdentityFeatures(2))
    model.training = False
    tracker = EpisodeTracker(1, model, SuccessGate(0.1, window=1))
    tracker.step(np.array([1.0]))
    info: dict = {}
    tracker.end(0, info)
    assert info["extrinsic_episode"]["r"] == 1.0
    assert not model.switched_off and tracker.pop_stats() == {}
