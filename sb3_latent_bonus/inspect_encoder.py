"""What does z encode? Sensitivity of z to each state factor, and probes from z to each factor.

Two views are needed, because the plain pooled view misleads: across prior tasks, the region of
``o_0`` identifies the task and the task fixes the layout of the other objects, so even
``z = o_0`` would "predict" the distractors there.

- **Sensitivity**: for held-out states, resample one factor at a time from its empirical
  distribution (its values in other held-out states) and measure how far ``z`` moves; each
  factor's share of the total.
- **Probes**: small held-out regressors (degree-3 polynomial ridge) from ``z`` to each
  factor, R^2 per factor, computed (a) *within* the rollouts of held-out new tasks, which is
  what the bonus sees, and (b) on held-out states whose factors were *shuffled*
  independently across states, which breaks every correlation between factors.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import combinations_with_replacement
from pathlib import Path
from typing import Any

import numpy as np

from sb3_latent_bonus.features import FeatureMap

#: A factor's observation entries: a slice or a list of indices.
FactorIndex = slice | list[int]

#: A factor whose positions vary less than this (standard deviation, arena units) within a new
#: task's rollouts is not probed there: its R^2 would measure noise.
MIN_WITHIN_STD = 0.01


def poly_features(z: np.ndarray, degree: int = 3) -> np.ndarray:
    """All monomials of the columns of ``z`` up to ``degree`` (with a constant column)."""
    cols = [np.ones(len(z))]
    for d in range(1, degree + 1):
        for combo in combinations_with_replacement(range(z.shape[1]), d):
            cols.append(np.prod(z[:, list(combo)], axis=1))
    return np.column_stack(cols)


def probe_r2(
    z: np.ndarray, target: np.ndarray, rng: np.random.Generator, degree: int = 3, ridge: float = 1e-3
) -> float:
    """Held-out R^2 of a polynomial ridge regression from ``z`` to ``target`` (70/30 split).

    For a multi-column target, R^2 = 1 - SSE / SST summed over the columns.
    """
    n = len(z)
    if n < 10:
        return float("nan")
    mu, sd = z.mean(0), z.std(0) + 1e-8
    x = poly_features((z - mu) / sd, degree)
    y = target.reshape(n, -1).astype(np.float64)
    perm = rng.permutation(n)
    cut = int(0.7 * n)
    tr, te = perm[:cut], perm[cut:]
    xtx = x[tr].T @ x[tr] + ridge * len(tr) * np.eye(x.shape[1])
    w = np.linalg.solve(xtx, x[tr].T @ y[tr])
    resid = y[te] - x[te] @ w
    sst = ((y[te] - y[tr].mean(0)) ** 2).sum()
    if sst < 1e-12:
        return float("nan")
    return float(1.0 - (resid**2).sum() / sst)


def sensitivity(
    feature_map: FeatureMap, states: np.ndarray, factors: dict[str, FactorIndex], rng: np.random.Generator
) -> dict[str, float]:
    """Mean distance ``z`` moves when one factor is resampled from the other states' values."""
    z0 = feature_map(states)
    out = {}
    for name, sl in factors.items():
        moved = states.copy()
        moved[:, sl] = states[rng.permutation(len(states))][:, sl]
        out[name] = float(np.linalg.norm(feature_map(moved) - z0, axis=1).mean())
    return out


def shuffle_factors(states: np.ndarray, factors: dict[str, FactorIndex], rng: np.random.Generator) -> np.ndarray:
    """A copy of ``states`` with each factor permuted independently across rows."""
    out = states.copy()
    for sl in factors.values():
        out[:, sl] = states[rng.permutation(len(states))][:, sl]
    return out


@dataclass
class EncoderReport:
    """The result of :func:`inspect_feature_map`; ``to_dict`` is the ``--json`` output."""

    factors: list[str]
    moving: list[str]
    sensitivity: dict[str, float]
    sensitivity_share: dict[str, float]
    moving_share: dict[str, float]
    r2_within_new_tasks: dict[str, float]
    r2_shuffled: dict[str, float]
    reward: dict[str, Any] = field(default_factory=dict)
    n_states: int = 0
    n_new_tasks: int = 0
    interest: str | None = None
    agent: str | None = None

    def goals(self) -> dict[str, Any]:
        """The targets for a good encoder, measured (empty without an ``interest`` factor):
        within-task R^2 of the factor of interest >= 0.9; its share of the moving factors'
        sensitivity >= 0.8; shuffled mean R^2 over the other moving factors but the agent <=
        0.2."""
        interest = self.interest
        if interest is None:
            return {}
        others = [f for f in self.moving if f not in (interest, self.agent)]
        mean_other = float(np.nanmean([self.r2_shuffled[f] for f in others])) if others else float("nan")
        within = self.r2_within_new_tasks.get(interest, float("nan"))
        share = self.moving_share.get(interest, float("nan"))
        return {
            f"r2_within_new_tasks[{interest}]": within,
            f"moving_share[{interest}]": share,
            "r2_shuffled_mean_other_objects": mean_other,
            "met": bool(within >= 0.9 and share >= 0.8 and mean_other <= 0.2),
        }

    def to_dict(self) -> dict[str, Any]:
        per_factor = {
            f: {
                "sensitivity": self.sensitivity[f],
                "sensitivity_share": self.sensitivity_share[f],
                "moving_share": self.moving_share.get(f),
                "r2_within_new_tasks": self.r2_within_new_tasks.get(f),
                "r2_shuffled": self.r2_shuffled[f],
            }
            for f in self.factors
        }
        return {
            "factors": per_factor,
            "moving_factors": self.moving,
            "reward": self.reward,
            "goals": self.goals(),
            "n_states": self.n_states,
            "n_new_tasks": self.n_new_tasks,
        }

    def table(self) -> str:
        """A plain-text table, one row per factor."""
        lines = [f"{'factor':8s} {'sens. share':>11s} {'moving share':>12s} {'R2 within':>9s} {'R2 shuffled':>11s}"]
        for f in self.factors:
            ms = self.moving_share.get(f)
            rw = self.r2_within_new_tasks.get(f, float("nan"))
            lines.append(
                f"{f:8s} {self.sensitivity_share[f]:11.1%} {'' if ms is None else f'{ms:.1%}':>12s} "
                f"{rw:9.3f} {self.r2_shuffled[f]:11.3f}"
            )
        g, k = self.goals(), self.interest
        if g:
            lines.append(
                f"goals: R2 within new tasks[{k}] {g[f'r2_within_new_tasks[{k}]']:.3f} (>= 0.9), "
                f"moving share[{k}] {g[f'moving_share[{k}]']:.1%} (>= 80%), shuffled mean R2 other "
                f"objects {g['r2_shuffled_mean_other_objects']:.3f} (<= 0.2): {'met' if g['met'] else 'NOT met'}"
            )
        if self.reward:
            lines.append(
                f"reward heads: mean AUC {self.reward.get('mean_auc', float('nan')):.3f}, "
                f"mean MSE {self.reward.get('mean_mse', float('nan')):.5f} "
                "(reward quality does not select a good encoder)"
            )
        return "\n".join(lines)


def inspect_feature_map(
    feature_map: FeatureMap,
    states: np.ndarray,
    factors: dict[str, FactorIndex],
    new_task_states: Sequence[np.ndarray] = (),
    static: Sequence[str] = (),
    interest: str | None = None,
    agent: str | None = None,
    seed: int = 0,
    max_states: int = 20_000,
) -> EncoderReport:
    """Measure which factors of the state move ``z`` (see the module docs).

    :param feature_map: the map to inspect (e.g. ``EncoderFeatures``).
    :param states: held-out states ``(n, obs_dim)`` (e.g. the prior tasks' validation split).
    :param factors: name -> slice or indices of the observation.
    :param new_task_states: one array of rollout states per held-out new task.
    :param static: factors that do not move within a task (the pusher's goal); the others are
        the moving factors.
    :param interest: the factor the reward depends on, for :meth:`EncoderReport.goals`.
    :param agent: the factor the agent moves directly (left out of the goals' "other" factors).
    :param seed: seeds the resampling and probe splits.
    :param max_states: subsample ``states`` to at most this many.
    """
    rng = np.random.default_rng(seed)
    states = np.asarray(states, dtype=np.float64)
    if len(states) > max_states:
        states = states[rng.choice(len(states), max_states, replace=False)]
    names = list(factors)
    for name in (*static, *(n for n in (interest, agent) if n is not None)):
        if name not in factors:
            raise ValueError(f"factor {name!r} is not among the factors {names}")
    moving = [n for n in names if n not in static]
    sens = sensitivity(feature_map, states, factors, rng)
    total = sum(sens.values()) or 1.0
    moving_total = sum(sens[f] for f in moving) or 1.0
    shuffled = shuffle_factors(states, factors, rng)
    z_shuf = feature_map(shuffled)
    r2_shuf = {f: probe_r2(z_shuf, shuffled[:, sl], rng) for f, sl in factors.items()}
    within: dict[str, float] = {}
    for f, sl in factors.items():
        scores = []
        for task_states in new_task_states:
            s = np.asarray(task_states, dtype=np.float64)
            if s[:, sl].std(0).max() < MIN_WITHIN_STD:  # the factor (almost) does not move in this task
                continue
            scores.append(probe_r2(feature_map(s), s[:, sl], rng))
        within[f] = float(np.nanmean(scores)) if scores else float("nan")
    return EncoderReport(
        factors=names,
        moving=moving,
        sensitivity=sens,
        sensitivity_share={f: v / total for f, v in sens.items()},
        moving_share={f: sens[f] / moving_total for f in moving},
        r2_within_new_tasks=within,
        r2_shuffled=r2_shuf,
        n_states=len(states),
        n_new_tasks=len(new_task_states),
        interest=interest,
        agent=agent,
    )


def auc(scores: np.ndarray, labels: np.ndarray) -> float:
    """Area under the ROC curve (rank formulation, ties averaged)."""
    labels = labels.astype(bool)
    n_pos, n_neg = int(labels.sum()), int((~labels).sum())
    if n_pos == 0 or n_neg == 0:
        return float("nan")
    order = np.argsort(scores, kind="mergesort")
    ranks = np.empty(len(scores))
    sorted_scores = scores[order]
    i = 0
    while i < len(scores):
        j = i
        while j + 1 < len(scores) and sorted_scores[j + 1] == sorted_scores[i]:
            j += 1
        ranks[order[i : j + 1]] = (i + j) / 2.0 + 1.0
        i = j + 1
    return float((ranks[labels].sum() - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg))


def plot_report(report: EncoderReport, path: str | Path) -> Path:
    """Bar charts: sensitivity share and the two probe views per factor."""
    from sb3_latent_bonus.plotting import pyplot, save_figure

    plt = pyplot()

    f = report.factors
    x = np.arange(len(f))
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4), dpi=120)
    axes[0].bar(x, [report.sensitivity_share[k] for k in f], color="tab:blue")
    axes[0].set_title("sensitivity of z: share per factor")
    axes[0].set_ylim(0, 1)
    w = 0.4
    within = [report.r2_within_new_tasks.get(k, np.nan) for k in f]
    axes[1].bar(x - w / 2, np.nan_to_num(within), w, label="within new tasks", color="tab:green")
    axes[1].bar(x + w / 2, [report.r2_shuffled[k] for k in f], w, label="shuffled factors", color="tab:orange")
    axes[1].set_title("probe R$^2$ from z to each factor")
    axes[1].set_ylim(min(0.0, *[report.r2_shuffled[k] for k in f]), 1.05)
    axes[1].legend(fontsize=8)
    for ax in axes:
        ax.set_xticks(x, f, rotation=45)
    return save_figure(fig, path)


def reward_quality(net: Any, dataset: Any, val_idx: Sequence[np.ndarray]) -> dict[str, Any]:
    """Per head, on its task's validation steps: AUC of the prediction for "rewarded" and MSE."""
    import torch

    per_head = []
    with torch.no_grad():
        for k, (log, idx) in enumerate(zip(dataset.tasks, val_idx)):
            _, pred = net(torch.as_tensor(log.obs[idx]))
            p = pred[:, k].numpy().astype(np.float64)
            r = log.reward[idx].astype(np.float64)
            per_head.append({"task_id": log.task_id, "auc": auc(p, r > 0), "mse": float(((p - r) ** 2).mean())})
    return {
        "heads": per_head,
        "mean_auc": float(np.nanmean([h["auc"] for h in per_head])),
        "mean_mse": float(np.mean([h["mse"] for h in per_head])),
    }
