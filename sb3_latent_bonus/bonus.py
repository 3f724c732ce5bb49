"""The bonus model: feature map + novelty model (VAE, RND or RE3) + beta schedule + normalisation.

One seam carries the paper's five methods and RND and RE3: the wrappers only ask a :class:`BonusModel` for the
bonuses of a batch of raw observations; the callback only asks it to fit the latents it saw.
Episodes, success and the switch-off rule belong to the wrappers
(:mod:`sb3_latent_bonus.episodes`); beta schedules to :mod:`sb3_latent_bonus.schedules`.
"""

from __future__ import annotations

import math
import warnings
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.running_mean_std import RunningMeanStd

from sb3_latent_bonus.episodes import SuccessGate
from sb3_latent_bonus.features import FeatureMap, ObsBatch, feature_map_from_dict
from sb3_latent_bonus.novelty import NOVELTY_MODELS, make_novelty_model, novelty_model_from_state_dict
from sb3_latent_bonus.schedules import BetaSchedule, make_schedule
from sb3_latent_bonus.serialization import check_finite, load_state, save_state

#: Version 2 keeps the success gate beside the model's state (version 1 kept it inside).
BONUS_FORMAT_VERSION = 2
_READABLE_VERSIONS = (1, 2)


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


class BonusStats:
    """Mean and spread of the bonuses given since the last :meth:`pop` (for the logger)."""

    def __init__(self) -> None:
        self._reset()

    def _reset(self) -> None:
        self.n = 0
        self._sum = self._sumsq = self._raw_sum = 0.0

    def add(self, weighted: np.ndarray, raw: np.ndarray) -> None:
        """Count a batch of bonuses: ``weighted`` (what the agent got) and ``raw`` (``-ELBO``)."""
        self.n += len(weighted)
        self._sum += float(weighted.sum())
        self._sumsq += float(np.dot(weighted, weighted))
        self._raw_sum += float(raw.sum())

    def pop(self) -> dict[str, float]:
        """``bonus/mean``, ``bonus/std`` and ``bonus/raw_mean`` (empty if nothing was added); resets."""
        if self.n == 0:
            return {}
        mean = self._sum / self.n
        out = {
            "bonus/mean": mean,
            "bonus/std": math.sqrt(max(self._sumsq / self.n - mean * mean, 0.0)),
            "bonus/raw_mean": self._raw_sum / self.n,
        }
        self._reset()
        return out


class _LatentBuffer:
    """The latents recorded since the last refit, the newest ``capacity`` of them."""

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self._parts: deque[np.ndarray] = deque()
        self.size = 0

    def add(self, z: np.ndarray) -> None:
        self._parts.append(np.array(z, dtype=np.float32))
        self.size += len(z)
        while self.size - len(self._parts[0]) >= self.capacity:
            self.size -= len(self._parts.popleft())

    def pop(self) -> np.ndarray:
        z = self.peek()
        self._parts.clear()
        self.size = 0
        return z

    def peek(self) -> np.ndarray:
        """The latents held, oldest first, without removing them (float32, ``(size, dim)``)."""
        return np.concatenate(list(self._parts)) if self._parts else np.zeros((0, 0), np.float32)


class _Reservoir:
    """A uniform sample of at most ``capacity`` of every latent added so far (Vitter's
    Algorithm R), drawn with a generator seeded by the number of latents seen, so that the
    sample depends on the latents alone and a model rebuilt from its state continues it."""

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self.data = np.zeros((0, 0), np.float32)
        #: latents offered so far (kept or not).
        self.n_seen = 0

    def add(self, z: np.ndarray) -> None:
        z = np.asarray(z, dtype=np.float32)
        if self.capacity == 0 or len(z) == 0:
            return
        if self.data.size == 0:
            self.data = np.zeros((0, z.shape[1]), np.float32)
        room = self.capacity - len(self.data)
        if room > 0:
            self.data = np.concatenate([self.data, z[:room]])
            self.n_seen = len(self.data)
            z = z[room:]
        if len(z) == 0:
            return
        rng = np.random.default_rng(self.n_seen)
        # the i-th of the rest is latent number n_seen + i + 1: it replaces a uniform slot with
        # probability capacity / (n_seen + i + 1)
        slots = rng.integers(0, self.n_seen + np.arange(1, len(z) + 1))
        kept = np.nonzero(slots < self.capacity)[0][::-1]
        # of the latents drawn into one slot the last one stays, as in the sequential algorithm
        _, last = np.unique(slots[kept], return_index=True)
        self.data[slots[kept[last]]] = z[kept[last]]
        self.n_seen += len(z)


#: a refit's score this many robust standard deviations from its median (the deviation floored
#: at 1, so near-constant scores do not count) makes the model warn, without ``bonus_clip``,
#: that the normaliser is being inflated: a ``-ELBO`` 1e6 nats above the median is no rare
#: state but a broken observation (an observation of 1e30 gives about 1e60).
OUTLIER_WARNING_REACH = 1e6


def _numeric_finite(values: Any, key: str | None = None) -> np.ndarray:
    """``values`` as an array, refused unless numeric and finite (``key``: its Dict key)."""
    array = np.asarray(values)
    where = "" if key is None else f"[{key!r}]"
    if array.dtype.kind not in "fiub":
        raise ValueError(
            f"observations{where} must be numeric arrays, got dtype {array.dtype}; a FeatureMap written for "
            "these observations must turn them into numbers first (BonusModel(feature_map=...))"
        )
    check_finite(array, f"observation{where}")
    return array


def _robust_spread(scores: np.ndarray) -> tuple[float, float]:
    """The median of ``scores`` and their robust standard deviation (1.4826 x the median
    absolute deviation); the deviation is 0 for no scores or a non-finite spread."""
    if len(scores) == 0:
        return 0.0, 0.0
    median = float(np.median(scores))
    spread = 1.4826 * float(np.median(np.abs(scores - median)))
    return median, spread if np.isfinite(spread) else 0.0


def _outlier_reach(scores: np.ndarray) -> float:
    """How many robust standard deviations (floored at 1) the score farthest from the median
    lies from it; 0 for no scores."""
    if len(scores) == 0:
        return 0.0
    median, spread = _robust_spread(scores)
    return float(np.max(np.abs(scores - median))) / max(spread, 1.0)


def _winsorized(scores: np.ndarray, reach: float) -> np.ndarray:
    """``scores`` clipped to the median plus or minus ``reach`` robust standard deviations;
    unchanged when that deviation is 0."""
    median, spread = _robust_spread(scores)
    if spread == 0.0:
        return scores
    return np.clip(scores, median - reach * spread, median + reach * spread)


#: the values of :class:`BonusModel`'s ``normalize``.
NORMALIZE_MODES = (True, False, "running", "refit")


class BonusModel:
    """``bonus(s) = beta * normalise(-ELBO(phi(s)))``, with the VAE refit on recent latents.

    ``-ELBO`` is the default novelty model's score; ``density="rnd"`` or ``"re3"`` puts RND's
    prediction error or RE3's k-th neighbour distance in its place (:mod:`sb3_latent_bonus.novelty`).

    :param feature_map: phi: :class:`~sb3_latent_bonus.features.SliceFeatures` (oracle),
        :class:`~sb3_latent_bonus.features.IdentityFeatures` (full state) or the learned encoder.
    :param beta: a number (constant), a schedule dict or a
        :class:`~sb3_latent_bonus.schedules.BetaSchedule`; typical values 0.01-1 with
        ``normalize=True``.
    :param normalize: divide the raw bonus by a standard deviation of the ``-ELBO``, so ``beta``
        means the same for every feature map. ``True`` or ``"running"``: SB3's
        ``RunningMeanStd`` over the ``-ELBO`` of every refit's latents since the start (CleanRL's
        RND does the same for its intrinsic reward); ``"refit"``: the standard deviation over
        the last refit's latents only, so the per-step spread of the bonus stays about ``beta``
        however far the early refits' ``-ELBO`` were spread; ``False``: no normalisation.
    :param bonus_clip: robust normalisation (off by default): with a number ``c``, raw scores
        are clipped to the normaliser's mean plus or minus ``c`` of its standard deviations, and
        each refit updates the normaliser with its scores winsorised at the median plus or minus
        ``c`` robust standard deviations (1.4826 x the median absolute deviation), so one huge
        but finite observation can neither inflate the normaliser for good nor pay a reward of
        1e60. It also caps the bonus of genuinely rare states, which is why it is not the default.
    :param pure_exploration: reward the bonus only, dropping the task reward (the paper's
        Appendix C).
    :param density: the model that scores phi(s): ``"vae"`` (default: a
        :class:`~sb3_latent_bonus.density.VAEDensity`, the paper's ``-ELBO``), ``"rnd"``
        (:class:`~sb3_latent_bonus.novelty.RNDNovelty`) or ``"re3"``
        (:class:`~sb3_latent_bonus.novelty.RE3Novelty`), built over phi's output with
        ``density_kwargs``; or a model object with the same interface.
    :param density_kwargs: arguments of the model ``density`` names.
    :param max_pending: most latents kept for the next refit (the newest are kept).
    :param history: refit on the latest rollout's latents plus a uniform sample of at most this
        many latents of all earlier rollouts (0, the default: the latest rollout only, the
        paper's refit). With a history the density estimates the states of every policy so far
        rather than the last one's, so a state is rare only if the whole run rarely visited it
        (the mixture of past policies of Hazan et al., 2019). The normaliser still takes the
        latest rollout's scores only.
    :param refit_warning_steps: warn once if this many observations were scored without a refit
        while no :class:`~sb3_latent_bonus.callbacks.VAERetrainCallback` is attached (default
        2,048: one rollout of SB3's default length); once a callback is attached (it refits
        after every rollout), only after 50,000.

    Before the first refit there is no density yet and the bonus is 0: the first rollout only
    collects latents (Algorithm 1 then scores rollout k with the VAE fitted on rollout k-1).
    Between two refits the bonus of an observation is a fixed function: the normaliser is
    updated only at a refit.
    """

    def __init__(
        self,
        feature_map: FeatureMap,
        beta: float | dict[str, Any] | BetaSchedule = 0.1,
        normalize: bool | str = True,
        pure_exploration: bool = False,
        density: str | Any | None = None,
        density_kwargs: dict[str, Any] | None = None,
        max_pending: int = 200_000,
        refit_warning_steps: int = 2048,
        bonus_clip: float | None = None,
        history: int = 0,
    ) -> None:
        if not isinstance(feature_map, FeatureMap):
            raise ValueError(f"feature_map must be a FeatureMap, got {type(feature_map).__name__}")
        if not isinstance(max_pending, int) or max_pending < 1:
            raise ValueError(f"max_pending must be an int >= 1, got {max_pending!r}")
        self.feature_map = feature_map
        self.schedule = make_schedule(beta)
        if normalize not in NORMALIZE_MODES:
            raise ValueError(f"normalize must be True, False, 'running' or 'refit', got {normalize!r}")
        #: ``"running"``, ``"refit"`` or ``None`` (no normalisation).
        self.normalize_mode: str | None = (
            "running" if normalize is True else None if normalize is False else str(normalize)
        )
        self.normalize = self.normalize_mode is not None
        if bonus_clip is not None and not (isinstance(bonus_clip, (int, float)) and bonus_clip > 0):
            raise ValueError(f"bonus_clip must be a number > 0 or None, got {bonus_clip!r}")
        self.bonus_clip = None if bonus_clip is None else float(bonus_clip)
        self.pure_exploration = bool(pure_exploration)
        self.density_kwargs = dict(density_kwargs or {})
        if density is None or isinstance(density, str):
            kind = "vae" if density is None else density
            if kind not in NOVELTY_MODELS:
                raise ValueError(f"density must be one of {list(NOVELTY_MODELS)} or a model object, got {kind!r}")
            #: the name of the novelty model (``"vae"``, ``"rnd"``, ``"re3"``).
            self.density_kind: str = kind
            self._density: Any = None
        else:
            missing = [m for m in ("fit", "score", "state_dict", "n_fits") if not hasattr(density, m)]
            if missing:
                raise ValueError(
                    f"density must be a name of {list(NOVELTY_MODELS)} or a model with fit, score, state_dict "
                    f"and n_fits; {type(density).__name__} has no {missing}"
                )
            self.density_kind = str(getattr(density, "kind", type(density).__name__))
            self._density = density
        if not isinstance(history, int) or isinstance(history, bool) or history < 0:
            raise ValueError(f"history must be an int >= 0 (latents of earlier rollouts refit on), got {history!r}")
        self.max_pending = max_pending
        self._history = _Reservoir(history)
        self.refit_warning_steps = refit_warning_steps
        self.normalizer = RunningMeanStd(shape=())
        #: False freezes the model (evaluation): nothing is recorded, nothing refit.
        self.training = True
        #: number of refits so far (the schedule's argument).
        self.iteration = 0
        #: True once a :class:`~sb3_latent_bonus.episodes.SuccessGate` switched the bonus off.
        self.switched_off = False
        #: factor of beta set by an annealing :class:`~sb3_latent_bonus.episodes.SuccessGate` (1 otherwise).
        self.gate_scale = 1.0
        #: the bonuses given since the logger last asked.
        self.stats = BonusStats()
        self._pending = _LatentBuffer(max_pending)
        self._since_fit = 0
        self._warned = False
        self._outlier_warned = False
        #: True once a callback that refits after every rollout manages this model.
        self.refit_attached = False

    @property
    def density(self) -> Any:
        """The novelty model (built on first use, when phi's output size is known)."""
        if self._density is None:
            self._density = make_novelty_model(self.density_kind, self.feature_map.output_dim, **self.density_kwargs)
        return self._density

    @property
    def history(self) -> int:
        """Most latents of earlier rollouts each refit adds to the latest rollout's (0: none)."""
        return self._history.capacity

    @property
    def beta(self) -> float:
        """The current weight of the bonus: the schedule's value times :attr:`gate_scale`, 0 once
        switched off."""
        return 0.0 if self.switched_off else self.schedule.value(self.iteration) * self.gate_scale

    def check_observation_space(self, space: Any) -> None:
        """Raise ``ValueError`` if phi cannot read observations of ``space``."""
        self.feature_map.check_observation_space(space)

    def switch_off(self) -> None:
        """Set the bonus to 0 for good (the success gate calls this)."""
        self.switched_off = True

    # ------------------------------------------------------------ scoring

    def bonus(self, obs: ObsBatch) -> np.ndarray:
        """The weighted bonuses ``beta * -ELBO(phi(obs)) / std`` of a batch of raw observations
        ``(n, obs_dim)`` (for a feature map that reads them: ``(n, *shape)``, or a dict of such
        arrays for a ``Dict`` space), shape ``(n,)``: the hot path.

        ``-ELBO`` is that of the VAE of the last refit (the bonus is 0 before the first) and
        ``std`` the normaliser's (fixed between refits). In training mode the latents are kept
        for the next refit and the bonuses counted in :attr:`stats`.
        """
        checked: ObsBatch
        if isinstance(obs, dict):  # a Dict space, for a feature map that reads it (FeatureMap docs)
            checked = {key: _numeric_finite(value, key) for key, value in obs.items()}
        else:
            checked = array = _numeric_finite(obs)
            needed = self.feature_map.input_dim
            if needed is not None and (array.ndim != 2 or array.shape[1] != needed):
                raise ValueError(
                    f"observations have shape {array.shape[1:] if array.ndim > 1 else array.shape} but "
                    f"{type(self.feature_map).__name__} reads {needed} values each; does the env return "
                    "observations of its declared observation_space?"
                )
        z = self.feature_map(checked)
        density = self._density
        if density is None or density.n_fits == 0:
            raw = weighted = np.zeros(len(z))
        else:
            raw = density.score(z)
            if self.normalize:
                std = self.normalizer_std
                scored = raw
                if self.bonus_clip is not None:
                    mean, reach = float(self.normalizer.mean), self.bonus_clip * std
                    scored = np.clip(raw, mean - reach, mean + reach)
                weighted = (self.beta / std) * scored
            else:
                weighted = self.beta * raw
        if self.training:
            self.stats.add(weighted, raw)
            self._record(z)
        return weighted

    @property
    def normalizer_std(self) -> float:
        """The standard deviation the raw bonus is divided by (floored at 1e-8)."""
        return math.sqrt(max(float(self.normalizer.var), 1e-16))

    def reward(self, extrinsic: np.ndarray | float, weighted_bonus: np.ndarray | float) -> Any:
        """The reward the agent trains on: task reward (unless pure exploration) plus bonus."""
        if self.pure_exploration:
            return weighted_bonus
        return extrinsic + weighted_bonus

    def _record(self, z: np.ndarray) -> None:
        self._pending.add(z)
        self._since_fit += len(z)
        limit = max(self.refit_warning_steps, 50_000) if self.refit_attached else self.refit_warning_steps
        if not self._warned and self._since_fit > limit:
            self._warned = True
            warnings.warn(
                f"the bonus model scored {self._since_fit} observations without a VAE refit; add "
                "sb3_latent_bonus.VAERetrainCallback() to model.learn(callback=...), or the bonus stays "
                "that of a VAE that never learns",
                stacklevel=3,
            )

    # ------------------------------------------------------------ fitting

    @property
    def n_pending(self) -> int:
        """Latents recorded since the last refit."""
        return self._pending.size

    def fit(self) -> FitResult | None:
        """Refit the density on the latents recorded since the last refit (with ``history``,
        together with the sample of earlier ones), then clear them.

        Also updates the normaliser with the new VAE's ``-ELBO`` of those latents (the scale of
        the next rollout's bonus). Returns ``None`` (and does nothing) if nothing was recorded
        or the model is frozen.
        """
        if not self.training or self._pending.size == 0:
            return None
        z = self._pending.pop()
        self._since_fit = 0
        earlier = self._history.data
        loss = self.density.fit(np.concatenate([z, earlier]) if len(earlier) else z)
        self._history.add(z)
        if self.normalize_mode == "refit":
            self.normalizer = RunningMeanStd(shape=())
        scores = self.density.score(z)
        if self.bonus_clip is None and self.normalize and not self._outlier_warned:
            reach = _outlier_reach(scores)
            if reach > OUTLIER_WARNING_REACH:
                self._outlier_warned = True
                warnings.warn(
                    f"refit {self.iteration + 1}: one latent's score lies {reach:.3g} robust standard deviations "
                    "from the median (a huge but finite observation?); it inflates the bonus normaliser for good, "
                    "so every later bonus is about 0. Pass bonus_clip=10 (robust normalisation) or fix the "
                    "observation",
                    stacklevel=2,
                )
        self.normalizer.update(scores if self.bonus_clip is None else _winsorized(scores, self.bonus_clip))
        self.iteration += 1
        return FitResult(loss=loss, n_latents=len(z), iteration=self.iteration)

    def pop_stats(self) -> dict[str, float]:
        """What the logger shows each rollout: ``bonus/beta``, ``bonus/iteration``,
        ``bonus/normalizer_std``, ``bonus/on`` and the :attr:`stats` of the bonuses given since
        the last call (which it resets)."""
        return {
            "bonus/beta": self.beta,
            "bonus/iteration": float(self.iteration),
            "bonus/normalizer_std": self.normalizer_std,
            "bonus/on": float(not self.switched_off),
            **self.stats.pop(),
        }

    # ------------------------------------------------------------ save/load

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to resume: tensors and plain values only."""
        return {
            "feature_map": self.feature_map.to_dict(),
            "schedule": self.schedule.to_dict(),
            "normalize": {None: False, "running": True}.get(self.normalize_mode, self.normalize_mode),
            "pure_exploration": self.pure_exploration,
            "switched_off": self.switched_off,
            "gate_scale": self.gate_scale,
            "density_kwargs": self.density_kwargs,
            "density": self.density.state_dict(),
            "density_kind": self.density_kind,
            "normalizer": {
                "mean": float(self.normalizer.mean),
                "var": float(self.normalizer.var),
                "count": float(self.normalizer.count),
            },
            "iteration": self.iteration,
            "max_pending": self.max_pending,
            "refit_warning_steps": self.refit_warning_steps,
            "bonus_clip": self.bonus_clip,
            "history": self.history,
            "history_latents": torch.from_numpy(self._history.data),
            "history_seen": self._history.n_seen,
            # the latents waiting for the next refit, so that a model saved mid-rollout refits
            # from the same latents as one that never stopped
            "pending": torch.from_numpy(self._pending.peek()),
            "since_fit": self._since_fit,
            "warned": self._warned,
            "outlier_warned": self._outlier_warned,
        }

    @classmethod
    def from_state_dict(cls, state: dict[str, Any]) -> BonusModel:
        """Rebuild a model from :meth:`state_dict`."""
        model = cls(
            feature_map=feature_map_from_dict(state["feature_map"]),
            beta=state["schedule"],
            normalize=state["normalize"],
            pure_exploration=state["pure_exploration"],
            density=novelty_model_from_state_dict(state["density"], state.get("density_kind", "vae")),
            density_kwargs=state["density_kwargs"],
            max_pending=state["max_pending"],
            refit_warning_steps=state["refit_warning_steps"],
            bonus_clip=state.get("bonus_clip"),
            history=int(state.get("history", 0)),
        )
        earlier = state.get("history_latents")
        if earlier is not None and earlier.numel():
            model._history.data = earlier.numpy().astype(np.float32)
            model._history.n_seen = int(state["history_seen"])
        n = state["normalizer"]
        if not all(math.isfinite(float(n[k])) for k in ("mean", "var", "count")):
            raise ValueError("the stored bonus normaliser holds NaN or inf: the bonus file is corrupt")
        model.normalizer.mean = np.asarray(n["mean"], dtype=np.float64)
        model.normalizer.var = np.asarray(n["var"], dtype=np.float64)
        model.normalizer.count = float(n["count"])
        model.iteration = int(state["iteration"])
        model.switched_off = bool(state["switched_off"])
        model.gate_scale = float(state.get("gate_scale", 1.0))
        pending = state.get("pending")
        if pending is not None and pending.numel():
            model._pending.add(pending.numpy())
        model._since_fit = int(state.get("since_fit", 0))
        model._warned = bool(state.get("warned", False))
        model._outlier_warned = bool(state.get("outlier_warned", False))
        return model

    def save(self, path: str | Path) -> Path:
        """Save the bonus state to one file (beside ``model.save``; VecNormalize-style).

        The wrappers' ``save_bonus`` also stores their success gate in the same file.
        """
        return save_bonus_file(path, self)

    @classmethod
    def load(cls, path: str | Path) -> BonusModel:
        """Load a bonus state saved by :meth:`save` or a wrapper's ``save_bonus`` (never
        unpickles code)."""
        return load_bonus_file(path)[0]

    def __repr__(self) -> str:
        return (
            f"BonusModel(feature_map={self.feature_map!r}, schedule={self.schedule!r}, "
            f"normalize={self.normalize_mode!r}, pure_exploration={self.pure_exploration}, "
            f"iteration={self.iteration}, training={self.training})"
        )


def save_bonus_file(path: str | Path, model: BonusModel, gate: SuccessGate | None = None) -> Path:
    """One file with a bonus model's state and, if given, its success gate's."""
    payload = {"state": model.state_dict(), "gate": None if gate is None else gate.to_dict()}
    return save_state(path, "bonus_model", BONUS_FORMAT_VERSION, payload)


def load_bonus_file(path: str | Path) -> tuple[BonusModel, SuccessGate | None]:
    """The model and success gate of a file written by :func:`save_bonus_file` (or format 1)."""
    file = load_state(path, "bonus_model", _READABLE_VERSIONS)
    state = dict(file["state"])
    if file["format_version"] == 1:  # the gate lived inside the model's state
        threshold, window = state.pop("success_threshold"), state.pop("success_window")
        successes = state.pop("successes")
        gate = SuccessGate.from_dict({"threshold": threshold, "window": window, "successes": successes})
        return BonusModel.from_state_dict(state), gate
    gate_state = file.get("gate")
    return BonusModel.from_state_dict(state), None if gate_state is None else SuccessGate.from_dict(gate_state)
