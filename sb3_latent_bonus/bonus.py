"""The bonus model: feature map + density + beta schedule + normalisation.

One seam carries the paper's five methods: the wrappers only ask a :class:`BonusModel` for the
bonuses of a batch of raw observations; the callback only asks it to fit the latents it saw.
"""

from __future__ import annotations

import math
import warnings
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sb3_latent_bonus.density import VAEDensity
from sb3_latent_bonus.features import FeatureMap, feature_map_from_dict
from sb3_latent_bonus.serialization import check_finite, load_state, save_state

BONUS_FORMAT_VERSION = 1


# ---------------------------------------------------------------- schedules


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


# --------------------------------------------------------------- normaliser


class RunningStd:
    """Running mean and variance of a stream of scalars (Chan et al.'s parallel update).

    :param epsilon: initial pseudo-count, so the first update is not divided by zero.
    """

    def __init__(self, epsilon: float = 1e-4) -> None:
        self.mean = 0.0
        self.var = 1.0
        self.count = epsilon

    def update(self, x: np.ndarray) -> None:
        """Add a batch of values."""
        x = np.asarray(x, dtype=np.float64).ravel()
        if x.size == 0:
            return
        batch_mean, batch_var, n = float(x.mean()), float(x.var()), x.size
        delta = batch_mean - self.mean
        total = self.count + n
        self.mean += delta * n / total
        m2 = self.var * self.count + batch_var * n + delta * delta * self.count * n / total
        self.var = m2 / total
        self.count = total

    @property
    def std(self) -> float:
        """Standard deviation, floored at 1e-8."""
        return math.sqrt(max(self.var, 1e-16))

    def to_dict(self) -> dict[str, float]:
        return {"mean": self.mean, "var": self.var, "count": self.count}

    @classmethod
    def from_dict(cls, d: dict[str, float]) -> RunningStd:
        r = cls()
        r.mean, r.var, r.count = float(d["mean"]), float(d["var"]), float(d["count"])
        return r


# --------------------------------------------------------------- the model


@dataclass(frozen=True)
class FitResult:
    """What one refit did, for the logger.

    :param loss: the VAE's mean negative ELBO in its last epoch.
    :param n_latents: how many latents it was fitted on.
    :param iteration: the iteration (number of refits) after this one.
    """

    loss: float
    n_latents: int
    iteration: int


class BonusModel:
    """``bonus(s) = beta * normalise(-ELBO(phi(s)))``, with the VAE refit on recent latents.

    :param feature_map: phi: :class:`~sb3_latent_bonus.features.SliceFeatures` (oracle),
        :class:`~sb3_latent_bonus.features.IdentityFeatures` (full state) or the learned encoder.
    :param beta: a number (constant), a schedule dict or a
        :class:`BetaSchedule`; typical values 0.01-1 with ``normalize=True``.
    :param normalize: divide the raw bonus by its running standard deviation, so ``beta`` means
        the same for every feature map (CleanRL's RND does the same for its intrinsic reward).
    :param pure_exploration: reward the bonus only, dropping the task reward (the paper's
        Appendix C).
    :param success_threshold: switch the bonus off for good once this fraction of the last
        ``success_window`` episodes succeeded (any task reward); ``None`` never.
    :param success_window: number of recent episodes for ``success_threshold``.
    :param density: the density model; by default a :class:`~sb3_latent_bonus.density.VAEDensity`
        over phi's output built with ``density_kwargs``.
    :param density_kwargs: arguments of the default VAE.
    :param max_pending: most latents kept for the next refit (the newest are kept).
    :param refit_warning_steps: warn once if this many observations were scored without a refit.

    Before the first refit there is no density yet and the bonus is 0: the first rollout only
    collects latents (Algorithm 1 then scores rollout k with the VAE fitted on rollout k-1).
    Between two refits the bonus of an observation is a fixed function: the normaliser's
    standard deviation is that of the last refit's ``-ELBO`` values, updated at each refit.
    """

    def __init__(
        self,
        feature_map: FeatureMap,
        beta: float | dict[str, Any] | BetaSchedule = 0.1,
        normalize: bool = True,
        pure_exploration: bool = False,
        success_threshold: float | None = None,
        success_window: int = 100,
        density: VAEDensity | None = None,
        density_kwargs: dict[str, Any] | None = None,
        max_pending: int = 200_000,
        refit_warning_steps: int = 50_000,
    ) -> None:
        if not isinstance(feature_map, FeatureMap):
            raise ValueError(f"feature_map must be a FeatureMap, got {type(feature_map).__name__}")
        if success_threshold is not None and not 0 < success_threshold <= 1:
            raise ValueError(f"success_threshold must be in (0, 1] or None, got {success_threshold}")
        if not isinstance(success_window, int) or success_window < 1:
            raise ValueError(f"success_window must be an int >= 1, got {success_window!r}")
        if not isinstance(max_pending, int) or max_pending < 1:
            raise ValueError(f"max_pending must be an int >= 1, got {max_pending!r}")
        self.feature_map = feature_map
        self.schedule = make_schedule(beta)
        self.normalize = bool(normalize)
        self.pure_exploration = bool(pure_exploration)
        self.success_threshold = success_threshold
        self.success_window = success_window
        self.density_kwargs = dict(density_kwargs or {})
        self._density = density
        self.max_pending = max_pending
        self.refit_warning_steps = refit_warning_steps
        self.normalizer = RunningStd()
        self.training = True
        self.iteration = 0
        self.switched_off = False
        self._successes: deque[bool] = deque(maxlen=success_window)
        self._pending: deque[tuple[np.ndarray, np.ndarray, np.ndarray]] = deque()
        self._n_pending = 0
        self._since_fit = 0
        self._warned = False
        self._rollout: dict[str, float] = {}
        self._episode_returns: list[float] = []
        self._reset_rollout_stats()

    # ------------------------------------------------------------ pieces

    @property
    def density(self) -> VAEDensity:
        """The density model (built on first use, when phi's output size is known)."""
        if self._density is None:
            self._density = VAEDensity(self.feature_map.output_dim, **self.density_kwargs)
        return self._density

    @property
    def beta(self) -> float:
        """The current weight of the bonus (0 once switched off by ``success_threshold``)."""
        return 0.0 if self.switched_off else self.schedule.value(self.iteration)

    def check_observation_space(self, space: Any) -> None:
        """Raise ``ValueError`` if phi cannot read observations of ``space``."""
        self.feature_map.check_observation_space(space)

    # ------------------------------------------------------------ scoring

    def raw_bonus(self, obs: np.ndarray) -> np.ndarray:
        """``-ELBO(phi(obs))`` of the current density, without recording anything (0 before the
        first refit)."""
        z = self._features(obs)
        if self._density is None or self._density.n_fits == 0:
            return np.zeros(len(z))
        return self._density.neg_elbo(z)

    def _features(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs)
        check_finite(obs, "observation")
        return self.feature_map(obs)

    def bonus(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Score a batch of raw observations ``(n, obs_dim)``: the hot path.

        Returns ``(weighted, raw)``, both ``(n,)``: ``raw = -ELBO(phi(obs))`` under the VAE of
        the last refit (0 before the first) and ``weighted = beta * raw / std`` (``std``: the
        normaliser's, fixed between refits). In training mode the latents and bonuses are
        recorded for the next refit and its statistics.
        """
        z = self._features(obs)
        density = self._density
        if density is None or density.n_fits == 0:
            raw = np.zeros(len(z))
            weighted = raw
        else:
            raw = density.neg_elbo(z)
            scale = self.beta / self.normalizer.std if self.normalize else self.beta
            weighted = scale * raw
        if self.training:
            self._record(z, weighted, raw)
        return weighted, raw

    def reward(self, extrinsic: np.ndarray | float, weighted_bonus: np.ndarray | float) -> Any:
        """The reward the agent trains on: task reward (unless pure exploration) plus bonus."""
        if self.pure_exploration:
            return weighted_bonus
        return extrinsic + weighted_bonus

    def _record(self, z: np.ndarray, weighted: np.ndarray, raw: np.ndarray) -> None:
        self._pending.append((np.array(z, dtype=np.float32), weighted, raw))
        self._n_pending += len(z)
        while self._n_pending - len(self._pending[0][0]) >= self.max_pending:
            self._n_pending -= len(self._pending.popleft()[0])
        self._since_fit += len(z)
        if not self._warned and self._since_fit > self.refit_warning_steps:
            self._warned = True
            warnings.warn(
                f"the bonus model scored {self._since_fit} observations without a VAE refit; add "
                "sb3_latent_bonus.VAERetrainCallback() to model.learn(callback=...), or the bonus stays "
                "that of a VAE that never learns",
                stacklevel=3,
            )

    def record_episode(self, extrinsic_return: float, success: bool) -> None:
        """Note a finished episode: its task return (logged) and success (for the gate)."""
        if not self.training:
            return
        self._episode_returns.append(float(extrinsic_return))
        self._successes.append(bool(success))
        if (
            self.success_threshold is not None
            and not self.switched_off
            and len(self._successes) == self.success_window
            and sum(self._successes) / self.success_window >= self.success_threshold
        ):
            self.switched_off = True

    # ------------------------------------------------------------ fitting

    @property
    def n_pending(self) -> int:
        """Latents recorded since the last refit."""
        return self._n_pending

    def fit(self) -> FitResult | None:
        """Refit the density on the latents recorded since the last refit, then clear them.

        Also updates the normaliser with the new VAE's ``-ELBO`` of those latents (the scale of
        the next rollout's bonus) and the statistics :meth:`rollout_stats` reports. Returns
        ``None`` (and does nothing) if nothing was recorded or the model is frozen.
        """
        if not self.training or self._n_pending == 0:
            return None
        pending = list(self._pending)
        self._pending.clear()
        self._n_pending = 0
        self._since_fit = 0
        z = np.concatenate([p[0] for p in pending])  # at most max_pending (bounded by _record)
        weighted = np.concatenate([p[1] for p in pending])
        raw = np.concatenate([p[2] for p in pending])
        r = self._rollout
        r["n"] += len(weighted)
        r["sum"] += float(weighted.sum())
        r["sumsq"] += float((weighted**2).sum())
        r["raw_sum"] += float(raw.sum())
        loss = self.density.fit(z)
        self.normalizer.update(self.density.neg_elbo(z))
        self.iteration += 1
        return FitResult(loss=loss, n_latents=len(z), iteration=self.iteration)

    def rollout_stats(self) -> dict[str, float]:
        """Statistics of the bonuses given since the previous call (for the logger): call it
        after :meth:`fit`; resets them."""
        r = self._rollout
        out: dict[str, float] = {"bonus/beta": self.beta, "bonus/iteration": float(self.iteration)}
        if r["n"] > 0:
            mean = r["sum"] / r["n"]
            out["bonus/mean"] = mean
            out["bonus/std"] = math.sqrt(max(r["sumsq"] / r["n"] - mean * mean, 0.0))
            out["bonus/raw_mean"] = r["raw_sum"] / r["n"]
        out["bonus/normalizer_std"] = self.normalizer.std
        if self._episode_returns:
            out["bonus/extrinsic_ep_rew_mean"] = float(np.mean(self._episode_returns))
        if self._successes:
            out["bonus/success_rate"] = sum(self._successes) / len(self._successes)
        self._reset_rollout_stats()
        return out

    def _reset_rollout_stats(self) -> None:
        self._rollout = {"n": 0.0, "sum": 0.0, "sumsq": 0.0, "raw_sum": 0.0}
        self._episode_returns = []

    # ------------------------------------------------------------ save/load

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to resume: tensors and plain values only."""
        return {
            "feature_map": self.feature_map.to_dict(),
            "schedule": self.schedule.to_dict(),
            "normalize": self.normalize,
            "pure_exploration": self.pure_exploration,
            "success_threshold": self.success_threshold,
            "success_window": self.success_window,
            "successes": [bool(s) for s in self._successes],
            "switched_off": self.switched_off,
            "density_kwargs": self.density_kwargs,
            "density": self.density.state_dict(),
            "normalizer": self.normalizer.to_dict(),
            "iteration": self.iteration,
            "max_pending": self.max_pending,
            "refit_warning_steps": self.refit_warning_steps,
        }

    def save(self, path: str | Path) -> Path:
        """Save the bonus state to one file (beside ``model.save``; VecNormalize-style)."""
        return save_state(path, "bonus_model", BONUS_FORMAT_VERSION, {"state": self.state_dict()})

    @classmethod
    def from_state_dict(cls, state: dict[str, Any]) -> BonusModel:
        """Rebuild a model from :meth:`state_dict`."""
        model = cls(
            feature_map=feature_map_from_dict(state["feature_map"]),
            beta=state["schedule"],
            normalize=state["normalize"],
            pure_exploration=state["pure_exploration"],
            success_threshold=state["success_threshold"],
            success_window=state["success_window"],
            density=VAEDensity.from_state_dict(state["density"]),
            density_kwargs=state["density_kwargs"],
            max_pending=state["max_pending"],
            refit_warning_steps=state["refit_warning_steps"],
        )
        model.normalizer = RunningStd.from_dict(state["normalizer"])
        model.iteration = int(state["iteration"])
        model.switched_off = bool(state["switched_off"])
        model._successes.extend(state["successes"])
        return model

    @classmethod
    def load(cls, path: str | Path) -> BonusModel:
        """Load a bonus state saved by :meth:`save` (never unpickles code)."""
        return cls.from_state_dict(load_state(path, "bonus_model", (BONUS_FORMAT_VERSION,))["state"])

    def __repr__(self) -> str:
        return (
            f"BonusModel(feature_map={self.feature_map!r}, schedule={self.schedule!r}, normalize={self.normalize}, "
            f"pure_exploration={self.pure_exploration}, iteration={self.iteration}, training={self.training})"
        )
