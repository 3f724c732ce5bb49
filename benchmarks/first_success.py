"""Does a run convert when it finds the reward early? For every run of a grid: when it first
reached the goal, and whether it solved its task (final success >= 0.8).

    python benchmarks/first_success.py docs/results/paper-trpo-sil-500k [--skip 1000006 1000008] [--early 50000]
    python benchmarks/first_success.py GRID --png found.png [--label L] [--compare LABEL=GRID ...] [--until N]

Reads the grid's aggregate ``results.json`` (its ``runs``: ``run_id``, ``final_success``,
``steps_to_first_success``). Prints, for all methods pooled, the runs and the solved runs by when
they first succeeded; per method, the runs that found the reward before ``--early`` steps and how
many of them were solved; and, within each task, of two runs that found the reward and whose
final success differs by at least 0.05, how often the one that found it sooner ends higher.
``--skip`` leaves tasks out (e.g. the ones that need no exploration).

``--png`` draws, per method (one colour each), the fraction of runs that have found the reward
by each step, for the grid (solid) and for every ``--compare`` grid (dashed, dotted,
dash-dotted), up to ``--until`` steps (default: the grid's budget). Two grids compare run by
run only where their runs share tasks and seeds.
"""

from __future__ import annotations

import argparse
import itertools
import json
from collections import defaultdict
from pathlib import Path

SOLVED = 0.8
BINS = (0, 25_000, 50_000, 100_000, 200_000, None)
#: the grid's line, then one style per ``--compare`` grid (colours are methods).
LINESTYLES = ("-", "--", ":", "-.", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 3)), (0, (8, 2)))


def parse_run_id(run_id: str) -> tuple[str, int]:
    """``(method, task)`` of ``ALGO-METHOD-taskTASK-seedSEED``."""
    _, method, task, _ = run_id.split("-")
    return method, int(task.removeprefix("task"))


def _within(step: int | None, lo: int, hi: int | None) -> bool:
    """``step`` is a first success in ``[lo, hi)`` (``hi=None``: no end)."""
    return step is not None and lo <= step and (hi is None or step < hi)


def _runs(grid: str, skip: set[int]) -> tuple[list[dict], int]:
    """The runs of a grid's aggregate ``results.json`` without the tasks in ``skip``, and the
    grid's steps per run."""
    summary = json.loads(Path(grid, "results.json").read_text())
    runs = [r for r in summary["runs"] if parse_run_id(r["run_id"])[1] not in skip]
    return runs, summary["config"]["total_steps"]


def found_by(runs: list[dict], steps: list[int]) -> list[float]:
    """The fraction of ``runs`` whose first success came at or before each of ``steps``."""
    firsts = [r["steps_to_first_success"] for r in runs]
    return [sum(f is not None and f <= s for f in firsts) / len(runs) for s in steps]


def _plot_found(grids: dict[str, list[dict]], until: int, png: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = list(range(0, until + 1, max(until // 200, 1)))
    by_grid: dict[str, dict[str, list[dict]]] = {}
    for label, runs in grids.items():
        per_method: dict[str, list[dict]] = defaultdict(list)
        for r in runs:
            per_method[parse_run_id(r["run_id"])[0]].append(r)
        by_grid[label] = per_method
    methods = list(dict.fromkeys(m for per_method in by_grid.values() for m in per_method))
    # one panel per method, one colour and line style per grid
    fig, axes = plt.subplots(1, len(methods), figsize=(4 * len(methods) + 3, 4), sharey=True, squeeze=False)
    for ax, method in zip(axes[0], methods):
        for i, (label, per_method) in enumerate(by_grid.items()):
            mine = per_method.get(method)
            if not mine:
                continue
            ax.plot(
                steps,
                found_by(mine, steps),
                color=f"C{i}",
                linestyle=LINESTYLES[i % len(LINESTYLES)],
                label=f"{label} ({len(mine)} runs)",
            )
        ax.set_title(method)
        ax.set_xlabel("env steps")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("runs that have reached the goal")
    # beside the panels, so that no curve is hidden behind it
    axes[0][-1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("grid", help="a folder with a benchmark's aggregate results.json")
    parser.add_argument("--skip", type=int, nargs="*", default=[], help="task ids to leave out")
    parser.add_argument("--early", type=int, default=50_000, help="steps that count as an early find")
    parser.add_argument("--png", help="draw the fraction of runs that found the reward by each step")
    parser.add_argument("--compare", nargs="*", default=[], metavar="LABEL=GRID", help="more grids for --png")
    parser.add_argument("--label", help="the grid's name in the --png legend (default: its folder)")
    parser.add_argument("--until", type=int, help="last step drawn by --png (default: the grid's budget)")
    args = parser.parse_args()
    skip = set(args.skip)
    runs, budget = _runs(args.grid, skip)
    if args.png:
        grids = {args.label or Path(args.grid).name: runs}
        for item in args.compare:
            label, sep, path = item.partition("=")
            if not sep:
                parser.error(f"--compare takes LABEL=GRID, got {item!r}")
            grids[label] = _runs(path, skip)[0]
        _plot_found(grids, args.until or budget, args.png)
        print(f"figure: {args.png}")
    found = [r for r in runs if r["steps_to_first_success"] is not None]
    print(f"{len(runs)} runs, {len(found)} found the reward" + (f" (tasks {args.skip} left out)" if args.skip else ""))
    print("\n| first success | runs | solved | mean final success |\n|---|---|---|---|")
    for lo, hi in itertools.pairwise(BINS):
        inside = [r for r in found if _within(r["steps_to_first_success"], lo, hi)]
        if not inside:
            continue
        solved = sum(r["final_success"] >= SOLVED for r in inside)
        mean = sum(r["final_success"] for r in inside) / len(inside)
        span = f"{lo // 1000}k-" + (f"{hi // 1000}k" if hi is not None else "end")
        print(f"| {span} | {len(inside)} | {solved} | {mean:.2f} |")
    per_method: dict[str, list[dict]] = defaultdict(list)
    for r in runs:
        per_method[parse_run_id(r["run_id"])[0]].append(r)
    print(f"\n| method | runs | found before {args.early:,} steps | of those solved | found later | of those solved |")
    print("|---|---|---|---|---|---|")
    for method, mine in per_method.items():
        early = [r for r in mine if _within(r["steps_to_first_success"], 0, args.early)]
        late = [r for r in mine if _within(r["steps_to_first_success"], args.early, None)]
        solved_early = sum(r["final_success"] >= SOLVED for r in early)
        solved_late = sum(r["final_success"] >= SOLVED for r in late)
        print(f"| {method} | {len(mine)} | {len(early)} | {solved_early} | {len(late)} | {solved_late} |")
    per_task: dict[int, list[dict]] = defaultdict(list)
    for r in found:
        per_task[parse_run_id(r["run_id"])[1]].append(r)
    sooner = later = 0
    for mine in per_task.values():
        for a, b in itertools.combinations(mine, 2):
            if a["steps_to_first_success"] == b["steps_to_first_success"]:
                continue
            if abs(a["final_success"] - b["final_success"]) < 0.05:
                continue
            first, second = sorted((a, b), key=lambda r: r["steps_to_first_success"])
            sooner += first["final_success"] > second["final_success"]
            later += first["final_success"] < second["final_success"]
    print(f"\nwithin a task, the sooner finder ends higher in {sooner} of {sooner + later} pairs")


if __name__ == "__main__":
    main()
