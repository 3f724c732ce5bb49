"""Does a setting learn as well (throughput) or better (conversion)? Learning curves of runs
under different per-run settings, with a table of their final success.

    python benchmarks/throughput_validation.py --png docs/_static/throughput_validation_trpo.png \\
        --title "TRPO, latent, validation task 2,000,001" \\
        --curve "before 0.2=runs/validation/trpo-before/runs/trpo-latent-task2000001-*,runs/ablate/before/*" \\
        --curve "now=runs/ablate/8x256-bs512/*"

Each ``--curve LABEL=GLOB[,GLOB...]`` names run folders (each holding a ``results.json`` written
by ``run_one``); the figure shows, per curve, the success-rate and return curves (mean over its
runs, 95% bootstrap band), and the script prints a markdown table of each curve's final success
(mean and per run), the fraction of runs that ever succeeded and the median steps to the first
success. Compare curves only on the same tasks and seeds.
"""

from __future__ import annotations

import argparse
import glob
import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from sb3_latent_bonus.plotting import pyplot, save_figure


def load_runs(patterns: list[str]) -> list[dict[str, Any]]:
    """The ``results.json`` of every run folder matching one of ``patterns``."""
    files = sorted({f for p in patterns for f in glob.glob(str(Path(p) / "results.json"))})
    return [json.loads(Path(f).read_text()) for f in files]


def band(curves: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean over runs and a 95% bootstrap band (bins where no episode ended are NaN)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(curves, axis=0)
        boots = np.array([np.nanmean(curves[rng.integers(0, len(curves), len(curves))], axis=0) for _ in range(500)])
        low, high = np.nanpercentile(boots, [2.5, 97.5], axis=0)
    return mean, low, high


def summary(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Final success (mean, per run by seed), ever-succeeded fraction, median steps to first success."""
    budget = runs[0]["spec"]["total_steps"]
    first = [r["steps_to_first_success"] if r["steps_to_first_success"] is not None else budget for r in runs]
    by_seed = sorted(runs, key=lambda r: (r["spec"]["task_id"], r["spec"]["seed"]))
    return {
        "runs": len(runs),
        "mean_final_success": float(np.mean([r["final_success"] for r in runs])),
        "per_run": [round(float(r["final_success"]), 2) for r in by_seed],
        "ever_succeeded": float(np.mean([r["steps_to_first_success"] is not None for r in runs])),
        "solved": float(np.mean([r["final_success"] >= 0.8 for r in runs])),
        "median_steps_to_first_success": float(np.median(first)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--curve", action="append", required=True, help="LABEL=GLOB[,GLOB...] of run folders")
    parser.add_argument("--title", default="", help="figure title")
    parser.add_argument("--png", required=True, help="figure path")
    args = parser.parse_args()
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), dpi=120)
    rng = np.random.default_rng(0)
    rows = []
    for text in args.curve:
        label, _, patterns = text.partition("=")
        runs = load_runs(patterns.split(","))
        if not runs:
            raise SystemExit(f"--curve {label}: no run folder with results.json matches {patterns}")
        rows.append((label, summary(runs)))
        steps = np.array(runs[0]["curve"]["steps"]) / 1000
        for ax, key in zip(axes, ("success", "return")):
            y = np.array([[np.nan if v is None else v for v in r["curve"][key]] for r in runs], dtype=float)
            mean, low, high = band(y, rng)
            (line,) = ax.plot(steps, mean, label=f"{label} ({len(runs)} runs)")
            ax.fill_between(steps, low, high, color=line.get_color(), alpha=0.15)
    axes[0].set_ylabel("success rate (episodes with reward)")
    axes[1].set_ylabel("task return per episode")
    for ax in axes:
        ax.set_xlabel("env steps (thousands)")
        ax.legend(fontsize=7)
    fig.suptitle(f"{args.title} (mean, 95% bootstrap band)", fontsize=10)
    png = save_figure(fig, args.png)
    header = ["settings", "runs", "mean final success", "final success per run", "ever succeeded"]
    header += ["median steps to first success", "solved (>= 0.8)"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for label, s in rows:
        per_run = " ".join(f"{v:.2f}" for v in s["per_run"])
        print(
            f"| {label} | {s['runs']} | {s['mean_final_success']:.2f} | {per_run} | {s['ever_succeeded']:.0%} "
            f"| {s['median_steps_to_first_success']:,.0f} | {s['solved']:.0%} |"
        )
    print(f"figure: {png}")


if __name__ == "__main__":
    main()
