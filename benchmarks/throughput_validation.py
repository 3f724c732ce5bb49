"""Does the faster run learn as well? Learning curves of the validation grids, before vs now.

    python benchmarks/throughput_validation.py [--root runs/validation] [--png docs/_static/throughput_validation.png]

Reads the four grids run with ``examples/validation/*.yaml`` (``trpo-now``, ``trpo-before``,
``ppo-now``, ``ppo-before`` under ``--root``: the same validation tasks, seeds and methods, only
the per-run settings differ) and draws, per algorithm, the success-rate and return curves of
both settings (mean over every run of the grid, 95% bootstrap band); prints a markdown table of
final success, the fraction of runs that ever succeeded and the steps to the first success.
"""

from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from sb3_latent_bonus.plotting import pyplot, save_figure

GRIDS = {"trpo": ("trpo-before", "trpo-now"), "ppo": ("ppo-before", "ppo-now")}
LABELS = {"before": "settings before 0.2", "now": "preset settings now"}


def load_runs(folder: Path) -> list[dict[str, Any]]:
    """Every finished run of a benchmark folder."""
    return [json.loads(p.read_text()) for p in sorted((folder / "runs").glob("*/results.json"))]


def band(curves: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean over runs and a 95% bootstrap band (bins where no episode ended are NaN)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(curves, axis=0)
        boots = np.array([np.nanmean(curves[rng.integers(0, len(curves), len(curves))], axis=0) for _ in range(500)])
        low, high = np.nanpercentile(boots, [2.5, 97.5], axis=0)
    return mean, low, high


def summary(runs: list[dict[str, Any]]) -> dict[str, float]:
    """Mean final success, ever-succeeded fraction, median steps to first success (budget if never)."""
    budget = runs[0]["spec"]["total_steps"]
    first = [r["steps_to_first_success"] if r["steps_to_first_success"] is not None else budget for r in runs]
    return {
        "runs": len(runs),
        "mean_final_success": float(np.mean([r["final_success"] for r in runs])),
        "ever_succeeded": float(np.mean([r["steps_to_first_success"] is not None for r in runs])),
        "median_steps_to_first_success": float(np.median(first)),
        "mean_seconds": float(np.mean([r["seconds"] for r in runs])),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--root", default="runs/validation", help="folder holding the four grids")
    parser.add_argument("--png", default="docs/_static/throughput_validation.png", help="figure path")
    args = parser.parse_args()
    root = Path(args.root)
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.4), dpi=120, squeeze=False)
    rng = np.random.default_rng(0)
    rows = []
    for row, (algo, (before, now)) in enumerate(GRIDS.items()):
        for name, folder in (("before", before), ("now", now)):
            runs = load_runs(root / folder)
            if not runs:
                continue
            rows.append((algo, name, summary(runs)))
            steps = np.array(runs[0]["curve"]["steps"])
            for col, key in enumerate(("success", "return")):
                y = np.array([[np.nan if v is None else v for v in r["curve"][key]] for r in runs], dtype=float)
                mean, low, high = band(y, rng)
                ax = axes[row][col]
                (line,) = ax.plot(steps / 1000, mean, label=f"{LABELS[name]} ({len(runs)} runs)")
                ax.fill_between(steps / 1000, low, high, color=line.get_color(), alpha=0.2)
                ax.set_title(f"{algo.upper()}: {'success rate' if key == 'success' else 'task return per episode'}")
                ax.set_xlabel("env steps (thousands)")
                ax.legend(fontsize=7)
    fig.suptitle("validation tasks 2,000,000-2,000,003 x 3 seeds, latent and oracle bonus (mean, 95% bootstrap band)")
    png = save_figure(fig, args.png)
    print(
        "| algorithm | settings | runs | mean final success | ever succeeded | median steps to first success "
        "| mean s per run |"
    )
    print("|---|---|---|---|---|---|---|")
    for algo, name, s in rows:
        print(
            f"| {algo.upper()} | {LABELS[name]} | {s['runs']} | {s['mean_final_success']:.3f} | "
            f"{s['ever_succeeded']:.0%} | {s['median_steps_to_first_success']:,.0f} | {s['mean_seconds']:.0f} |"
        )
    print(f"figure: {png}")


if __name__ == "__main__":
    main()
