"""Beta schedules: the weight of the bonus as a function of the number of VAE refits so far.

A schedule is built from a number (constant), a dict ``{"type": ..., "beta": ..., ...}`` (what
config files and saved states hold) or a :class:`BetaSchedule` (:func:`make_schedule`).
"""

from __future__ import annotations

import math
from typing import Any


class BetaSchedule:
    """Weight of the bonus as a function of the iteration (number of VAE refits so far).

    :param beta: the initial weight, >= 0.
    """

    kind = "constant"

    def __init__(self, beta: float) -> None:
        if not (isinstance(beta, (int, float)) and math.isfinite(beta) and beta >= 0):
            raise ValueError(f"beta must be a finite number >= 0, got {beta!r}")
        self.beta = float(beta)

    def value(self, iteration: int) -> float:
        """Beta at ``iteration`` (0 for the first rollout)."""
        return self.beta

    def to_dict(self) -> dict[str, Any]:
        """The schedule as plain values (for config files and saved state)."""
        return {"type": self.kind, "beta": self.beta}

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.to_dict().items() if k != "type")
        return f"{type(self).__name__}({args})"


class ConstantBeta(BetaSchedule):
    """beta, always."""


class InversePowerBeta(BetaSchedule):
    """beta * (iteration + 1) ** -d, as in the first author's code.

    :param d: decay exponent, >= 0 (0 is constant).
    """

    kind = "inverse_power"

    def __init__(self, beta: float, d: float = 0.5) -> None:
        super().__init__(beta)
        if not d >= 0:
            raise ValueError(f"d must be >= 0, got {d}")
        self.d = float(d)

    def value(self, iteration: int) -> float:
        return self.beta * (iteration + 1) ** (-self.d)

    def to_dict(self) -> dict[str, Any]:
        return {**super().to_dict(), "d": self.d}


class ExponentialBeta(BetaSchedule):
    """beta * rate ** iteration.

    :param rate: decay per iteration, in (0, 1].
    """

    kind = "exponential"

    def __init__(self, beta: float, rate: float = 0.99) -> None:
        super().__init__(beta)
        if not 0 < rate <= 1:
            raise ValueError(f"rate must be in (0, 1], got {rate}")
        self.rate = float(rate)

    def value(self, iteration: int) -> float:
        return self.beta * self.rate**iteration

    def to_dict(self) -> dict[str, Any]:
        return {**super().to_dict(), "rate": self.rate}


class LinearBeta(BetaSchedule):
    """beta * max(0, 1 - iteration / iterations): zero after ``iterations`` refits.

    :param iterations: number of iterations to reach zero, >= 1.
    """

    kind = "linear"

    def __init__(self, beta: float, iterations: int = 100) -> None:
        super().__init__(beta)
        if not isinstance(iterations, int) or iterations < 1:
            raise ValueError(f"iterations must be an int >= 1, got {iterations!r}")
        self.iterations = iterations

    def value(self, iteration: int) -> float:
        return self.beta * max(0.0, 1.0 - iteration / self.iterations)

    def to_dict(self) -> dict[str, Any]:
        return {**super().to_dict(), "iterations": self.iterations}


_SCHEDULES: dict[str, type[BetaSchedule]] = {
    cls.kind: cls for cls in (ConstantBeta, InversePowerBeta, ExponentialBeta, LinearBeta)
}


def make_schedule(spec: float | dict[str, Any] | BetaSchedule) -> BetaSchedule:
    """A schedule from a number (constant), a dict ``{"type": ..., "beta": ..., ...}`` or itself.

    >>> make_schedule({"type": "inverse_power", "beta": 0.1, "d": 1.0}).value(3)
    0.025
    """
    if isinstance(spec, BetaSchedule):
        return spec
    if isinstance(spec, bool):
        raise ValueError(f"beta must be a number, a schedule dict or a BetaSchedule, got {spec!r}")
    if isinstance(spec, (int, float)):
        return ConstantBeta(spec)
    if isinstance(spec, dict):
        spec = dict(spec)
        kind = spec.pop("type", "constant")
        if kind not in _SCHEDULES:
            raise ValueError(f"beta schedule type must be one of {sorted(_SCHEDULES)}, got {kind!r}")
        try:
            return _SCHEDULES[kind](**spec)
        except TypeError as exc:
            raise ValueError(f"bad arguments for beta schedule {kind!r}: {exc}") from None
    raise ValueError(f"beta must be a number, a schedule dict or a BetaSchedule, got {type(spec).__name__}")
