"""Episodes seen by the bonus wrappers: task return, length and success per env, and the
success gate that switches the bonus off.

The wrappers keep an :class:`EpisodeTracker`; at each episode end it writes the task
(extrinsic) return into ``info["extrinsic_episode"]``, counts the episode's success and feeds
the :class:`SuccessGate`, which switches its bonus model off once enough recent episodes
succeeded.
"""

from __future__ import annotations

from collections import deque
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from sb3_latent_bonus.bonus import BonusModel

#: Episodes over which ``bonus/success_rate`` is reported.
SUCCESS_RATE_WINDOW = 100


class SuccessGate:
    """Switch the bonus off for good once ``threshold`` of the last ``window`` episodes succeeded.

    :param threshold: a fraction in (0, 1], or ``None`` to never switch off.
    :param window: number of recent episodes it looks at (the window must be full).
    :param anneal: also scale the bonus down as successes come: by :meth:`scale`,
        ``1 - (successes in the window / window) / threshold``, so it fades linearly from the
        first success to the switch-off instead of staying whole until then.

    >>> gate = SuccessGate(0.5, window=2)
    >>> gate.record(True), gate.record(False), gate.record(True)
    (False, True, True)
    >>> gate = SuccessGate(0.5, window=4, anneal=True)
    >>> gate.record(True), gate.scale()
    (False, 0.5)
    """

    def __init__(self, threshold: float | None = None, window: int = 100, anneal: bool = False) -> None:
        if threshold is not None and not (isinstance(threshold, (int, float)) and 0 < threshold <= 1):
            raise ValueError(f"success_threshold must be in (0, 1] or None, got {threshold!r}")
        if isinstance(window, bool) or not isinstance(window, int) or window < 1:
            raise ValueError(f"success_window must be an int >= 1, got {window!r}")
        if not isinstance(anneal, bool):
            raise ValueError(f"success_anneal must be True or False, got {anneal!r}")
        if anneal and threshold is None:
            raise ValueError("success_anneal=True needs a success_threshold to anneal towards")
        self.threshold = None if threshold is None else float(threshold)
        self.window = window
        self.anneal = anneal
        self.successes: deque[bool] = deque(maxlen=window)

    def scale(self) -> float:
        """The factor of the bonus now: 1 without ``anneal``, else
        ``max(0, 1 - (successes / window) / threshold)``."""
        if not self.anneal or self.threshold is None:
            return 1.0
        return max(0.0, 1.0 - sum(self.successes) / self.window / self.threshold)

    def record(self, success: bool) -> bool:
        """Count one finished episode; True if the gate is (now) open: the bonus must be off."""
        self.successes.append(bool(success))
        return (
            self.threshold is not None
            and len(self.successes) == self.window
            and sum(self.successes) / self.window >= self.threshold
        )

    def to_dict(self) -> dict[str, Any]:
        """The gate as plain values."""
        return {
            "threshold": self.threshold,
            "window": self.window,
            "anneal": self.anneal,
            "successes": [bool(s) for s in self.successes],
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SuccessGate:
        """Rebuild a gate saved with :meth:`to_dict`."""
        gate = cls(d["threshold"], int(d["window"]), bool(d.get("anneal", False)))
        gate.successes.extend(bool(s) for s in d["successes"])
        return gate

    def __repr__(self) -> str:
        anneal = ", anneal=True" if self.anneal else ""
        return f"SuccessGate(threshold={self.threshold}, window={self.window}{anneal}, seen={len(self.successes)})"


class EpisodeTracker:
    """Task return, length and success of the running episode of each of ``n_envs`` envs.

    An episode succeeds if any step got a task reward > 0 or its last ``info`` says
    ``is_success``.

    :param n_envs: number of envs.
    :param model: the bonus model the gate switches off.
    :param gate: the success gate (default: one that never switches off).
    """

    def __init__(self, n_envs: int, model: BonusModel, gate: SuccessGate | None = None) -> None:
        self.model = model
        self.gate = gate if gate is not None else SuccessGate()
        self.returns = np.zeros(n_envs)
        self.lengths = np.zeros(n_envs, dtype=np.int64)
        self.success = np.zeros(n_envs, dtype=bool)
        self._recent: deque[bool] = deque(maxlen=SUCCESS_RATE_WINDOW)
        self._finished_returns: list[float] = []

    def reset_envs(self) -> None:
        """Forget the running episodes (the env was reset); the gate keeps its history."""
        self.returns[:] = 0.0
        self.lengths[:] = 0
        self.success[:] = False

    def step(self, extrinsic: np.ndarray) -> None:
        """Add one step's task rewards, one per env."""
        self.returns += extrinsic
        self.lengths += 1
        self.success |= extrinsic > 0

    def end(self, i: int, info: dict[str, Any]) -> None:
        """Env ``i``'s episode ended: write ``info["extrinsic_episode"]`` and count it."""
        success = bool(self.success[i]) or bool(info.get("is_success", False))
        info["extrinsic_episode"] = {"r": float(self.returns[i]), "l": int(self.lengths[i])}
        if self.model.training:
            self._finished_returns.append(float(self.returns[i]))
            self._recent.append(success)
            if self.gate.record(success) and not self.model.switched_off:
                self.model.switch_off()
            self.model.gate_scale = self.gate.scale()
        self.returns[i], self.lengths[i], self.success[i] = 0.0, 0, False

    def pop_stats(self) -> dict[str, float]:
        """``bonus/extrinsic_ep_rew_mean`` of the episodes finished since the last call and
        ``bonus/success_rate`` over the last 100 episodes (each only once there is one)."""
        out: dict[str, float] = {}
        if self._finished_returns:
            out["bonus/extrinsic_ep_rew_mean"] = float(np.mean(self._finished_returns))
        if self._recent:
            out["bonus/success_rate"] = sum(self._recent) / len(self._recent)
        self._finished_returns = []
        return out
