from __future__ import annotations

import pytest

from sb3_latent_bonus.schedules import ConstantBeta, ExponentialBeta, InversePowerBeta, LinearBeta, make_schedule


def test_schedules_have_exact_values() -> None:
    assert ConstantBeta(0.2).value(50) == 0.2
    assert InversePowerBeta(0.1, d=1.0).value(0) == 0.1
    assert InversePowerBeta(0.1, d=1.0).value(4) == pytest.approx(0.02)
    assert ExponentialBeta(1.0, rate=0.5).value(3) == 0.125
    assert LinearBeta(1.0, iterations=4).value(1) == 0.75
    assert LinearBeta(1.0, iterations=4).value(9) == 0.0
    assert make_schedule(0.3).value(7) == 0.3
    for s in (ConstantBeta(0.2), InversePowerBeta(0.1, 0.7), ExponentialBeta(0.5, 0.9), LinearBeta(0.4, 10)):
        assert make_schedule(s.to_dict()).to_dict() == s.to_dict()


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        (-0.1, "beta must be a finite number >= 0"),
        (float("nan"), "beta"),
        ({"type": "cosine", "beta": 0.1}, "schedule type"),
        ({"type": "linear", "beta": 0.1, "iterations": 0}, "iterations"),
        ({"type": "exponential", "beta": 0.1, "rate": 1.5}, "rate"),
        ({"type": "constant", "beta": 0.1, "speed": 2}, "bad arguments"),
        ("0.1", "beta must be a number"),
    ],
)
def test_bad_schedules_are_refused(spec: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        make_schedule(spec)  # type: ignore[arg-type]
