"""Several grids side by side: per method, the runs that reached the goal and the runs solved.

    python benchmarks/grid_summary.py "163,840 steps=docs/results/paper-trpo" \\
        "500k=docs/results/paper-trpo-500k" ... [--png summary.png] [--title T]

Each argument is ``LABEL=GRID``, a folder with a benchmark's aggregate ``results.json``. Prints
one markdown table, a row per grid and a column per method (the methods of the first grid, in
its order): ``solved% / reached%`` (solved: final success >= 0.8, the aggregate's own
``solved_fraction``; reached: the run's first success came within its budget,
``ever_succeeded_fraction``). ``--png`` draws both, with the aggregate's 95% stratified-bootstrap
interval of the solved fraction as error bars. ``--bar`` adds issue 11's bar for the last
grid: latent's solved fraction (goal 0.6), its ratio to the oracle's in the same grid (goal
0.9) and to each of full state, action entropy and none at that method's best grid of those
given (goal 2; a grid without the method is skipped), and, where the last grid has the method,
within that grid too (the same settings for every method).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any


def load(grid: str) -> dict[str, Any]:
    """A grid's aggregate ``results.json``."""
    return json.loads(Path(grid, "results.json").read_text())


def _plot(grids: dict[str, dict[str, Any]], methods: list[str], png: str, title: str | None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(1, 2, figsize=(12, 4 + 0.2 * len(grids)), sharey=True)
    width = 0.8 / len(grids)
    x = np.arange(len(methods))
    for i, (label, summary) in enumerate(grids.items()):
        entries = [summary["methods"].get(m) for m in methods]
        offset = x - 0.4 + (i + 0.5) * width
        solved = [np.nan if e is None else e["solved_fraction"] for e in entries]
        low = [0.0 if e is None else e["solved_fraction"] - e["solved_fraction_ci95"][0] for e in entries]
        high = [0.0 if e is None else e["solved_fraction_ci95"][1] - e["solved_fraction"] for e in entries]
        reached = [np.nan if e is None else e["ever_succeeded_fraction"] for e in entries]
        axes[0].bar(offset, reached, width, label=label, color=f"C{i}")
        axes[1].bar(offset, solved, width, yerr=[low, high], capsize=2, label=label, color=f"C{i}")
    for ax, name in zip(axes, ("runs that reached the goal", "runs solved (final success >= 0.8)")):
        ax.set_xticks(x, methods, rotation=20)
        ax.set_title(name)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("fraction of runs")
    # below the panels, so that no bar is hidden behind it
    handles, labels = axes[0].get_legend_handles_labels()
    n_cols = 2 if len(grids) > 3 else len(grids)
    fig.legend(handles, labels, loc="lower center", ncol=n_cols, fontsize=8, frameon=False)
    if title:
        fig.suptitle(title)
    n_rows = -(-len(grids) // n_cols)
    fig.tight_layout(rect=(0, 0.045 * n_rows + 0.02, 1, 1))
    fig.savefig(png, dpi=120)
    plt.close(fig)


BAR_BASELINES = ("full", "action_entropy", "none")


def bar(grids: dict[str, dict[str, Any]]) -> list[str]:
    """Issue 11's bar for the last of ``grids`` (see the module docs), one line per term."""
    label, last = list(grids.items())[-1]
    methods = last["methods"]
    if "latent" not in methods:
        return [f"the last grid ({label}) has no latent runs"]
    latent = methods["latent"]["solved_fraction"]
    low, high = methods["latent"]["solved_fraction_ci95"]
    lines = [f"latent solves {latent:.0%} of runs in {label} (CI {low:.0%}-{high:.0%}; goal 60%)"]
    if "oracle" in methods:
        oracle = methods["oracle"]["solved_fraction"]
        ratio = f"{latent / oracle:.2f}x" if oracle else "any multiple"
        lines.append(f"latent / oracle ({oracle:.0%}), same grid: {ratio} (goal 0.9x)")
    for method in BAR_BASELINES:
        best = [(g["methods"][method]["solved_fraction"], name) for name, g in grids.items() if method in g["methods"]]
        if not best:
            lines.append(f"latent / {method}: no grid has {method} runs")
            continue
        value, name = max(best)
        ratio = f"{latent / value:.2f}x" if value else "any multiple"
        same = ""
        if method in methods:
            own = methods[method]["solved_fraction"]
            same = f"; in the same grid ({own:.0%}): " + (f"{latent / own:.2f}x" if own else "any multiple")
        lines.append(f"latent / {method} at its best grid ({value:.0%}, {name}): {ratio} (goal 2x){same}")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("grids", nargs="+", metavar="LABEL=GRID")
    parser.add_argument("--png", help="draw the two fractions per method and grid")
    parser.add_argument("--title", help="the figure's title")
    parser.add_argument("--bar", action="store_true", help="issue 11's bar for the last grid")
    args = parser.parse_args()
    grids: dict[str, dict[str, Any]] = {}
    for item in args.grids:
        label, sep, path = item.partition("=")
        if not sep:
            parser.error(f"each grid is LABEL=GRID, got {item!r}")
        grids[label] = load(path)
    methods = list(next(iter(grids.values()))["methods"])
    print("solved / reached the goal, % of runs\n")
    print("| grid | runs | " + " | ".join(methods) + " |")
    print("|---|---|" + "---|" * len(methods))
    for label, summary in grids.items():
        cells = []
        for m in methods:
            e = summary["methods"].get(m)
            cells.append("" if e is None else f"{e['solved_fraction']:.0%} / {e['ever_succeeded_fraction']:.0%}")
        print(f"| {label} | {len(summary['runs'])} | " + " | ".join(cells) + " |")
    if args.bar:
        print("\nissue 11's bar\n")
        for line in bar(grids):
            print(f"- {line}")
    if args.png:
        _plot(grids, methods, args.png, args.title)
        print(f"\nfigure: {args.png}")


if __name__ == "__main__":
    main()
