"""Aggregate metrics across tasks x seeds, as rliable (Agarwal et al., 2021) defines them.

Scores are arrays of shape ``(n_seeds, n_tasks)`` (runs x tasks), one per method.

- **IQM**: the interquartile mean of all runs pooled, the mean of the middle 50% of scores
  (``scipy.stats.trim_mean(x, 0.25)``: a quarter of the scores cut off each end, fractional
  cuts rounded down).
- **Stratified bootstrap CI**: resample the runs *within each task* with replacement,
  recompute the statistic; the percentile interval of the resamples.
- **Probability of improvement** P(X > Y): per task, the Mann-Whitney statistic over all pairs
  of runs (ties count one half), averaged over tasks.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean of all entries of ``scores``.

    >>> iqm(np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 100.0]))
    3.5
    """
    x = np.sort(np.asarray(scores, dtype=np.float64).ravel())
    if x.size == 0:
        raise ValueError("iqm of an empty array")
    cut = int(0.25 * x.size)
    return float(x[cut : x.size - cut].mean())


def stratified_bootstrap_ci(
    scores: np.ndarray,
    statistic: Callable[[np.ndarray], float] = iqm,
    n_resamples: int = 2000,
    confidence: float = 0.95,
    seed: int = 0,
) -> tuple[float, float, float]:
    """``(point, low, high)``: the statistic and its stratified-bootstrap percentile interval.

    :param scores: ``(n_runs, n_tasks)``; runs are resampled within each task (column).
    """
    scores = np.asarray(scores, dtype=np.float64)
    if scores.ndim != 2 or scores.size == 0:
        raise ValueError(f"scores must have shape (n_runs, n_tasks), got {scores.shape}")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    rng = np.random.default_rng(seed)
    n_runs, n_tasks = scores.shape
    stats = np.empty(n_resamples)
    cols = np.arange(n_tasks)
    for b in range(n_resamples):
        idx = rng.integers(0, n_runs, size=(n_runs, n_tasks))
        stats[b] = statistic(scores[idx, cols])
    alpha = (1 - confidence) / 2
    low, high = np.quantile(stats, [alpha, 1 - alpha])
    return statistic(scores), float(low), float(high)


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """P(X > Y): per task the fraction of run pairs where x beats y (ties 1/2), averaged.

    :param x: ``(n_runs_x, n_tasks)`` scores of one method.
    :param y: ``(n_runs_y, n_tasks)`` scores of another, same tasks.

    >>> probability_of_improvement(np.array([[1.0], [3.0]]), np.array([[2.0], [3.0]]))
    0.375
    """
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if x.ndim != 2 or y.ndim != 2 or x.shape[1] != y.shape[1]:
        raise ValueError(f"x and y must be (n_runs, n_tasks) with the same tasks, got {x.shape} and {y.shape}")
    per_task = []
    for t in range(x.shape[1]):
        a, b = x[:, t][:, None], y[:, t][None, :]
        per_task.append(float(((a > b) + 0.5 * (a == b)).mean()))
    return float(np.mean(per_task))
