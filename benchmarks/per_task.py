"""One grid per task and method: runs solved / runs that reached the goal, against other grids.

    python benchmarks/per_task.py docs/results/paper-trpo-gsde100-then-gaussian-500k-all \\
        --compare "the Gaussian grid=docs/results/paper-trpo-sil-after128-kl01-500k"

Reads a benchmark's aggregate ``results.json`` (its ``runs``: ``run_id`` ``ALGO-METHOD-taskT-seedS``,
``final_success``, ``steps_to_first_success``) and prints one markdown table: a row per method,
a column per task with ``solved / reached`` over the task's seeds (solved: final success >=
0.8; reached: a first success within the budget), then the totals and the mean final success.
Each ``--compare LABEL=GRID`` adds the same totals over the same runs (run ids) of another grid,
so that two settings compare on the same tasks and seeds.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

SOLVED = 0.8
NAMES = {
    "latent": "latent",
    "oracle": "oracle",
    "full": "full state",
    "action_entropy": "action entropy",
    "none": "none",
    "rnd": "RND",
    "re3": "RE3",
}


def load_runs(grid: str) -> dict[str, dict[str, Any]]:
    """A grid's runs by ``run_id``, from its aggregate ``results.json``."""
    runs = json.loads(Path(grid, "results.json").read_text())["runs"]
    return {run["run_id"]: run for run in runs}


def parse_run_id(run_id: str) -> tuple[str, int, int]:
    """``(method, task, seed)`` of a run id ``ALGO-METHOD-taskT-seedS``."""
    _, method, task, seed = run_id.split("-")
    return method, int(task.removeprefix("task")), int(seed.removeprefix("seed"))


def counts(runs: list[dict[str, Any]]) -> str:
    """``solved / reached`` over ``runs``."""
    solved = sum(run["final_success"] >= SOLVED for run in runs)
    reached = sum(run["steps_to_first_success"] is not None for run in runs)
    return f"{solved} / {reached}"


def mean_final(runs: list[dict[str, Any]]) -> str:
    """The mean final success over ``runs`` (empty: ``-``)."""
    return f"{sum(run['final_success'] for run in runs) / len(runs):.3f}" if runs else "-"


def table(grid: dict[str, dict[str, Any]], compare: dict[str, dict[str, dict[str, Any]]]) -> list[str]:
    """The markdown table's lines (see the module docs)."""
    keys = {run_id: parse_run_id(run_id) for run_id in grid}
    tasks = sorted({task for _, task, _ in keys.values()})
    present = {method for method, _, _ in keys.values()}
    methods = [m for m in NAMES if m in present] + sorted(present - set(NAMES))
    header = ["method", *(f"{task:,}" for task in tasks), "solved / reached", "mean final success"]
    for label in compare:
        header += [f"{label}: solved / reached", "mean final success"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for method in methods:
        ids = sorted(run_id for run_id, key in keys.items() if key[0] == method)
        runs = [grid[run_id] for run_id in ids]
        cells = [NAMES.get(method, method)]
        cells += [counts([grid[i] for i in ids if keys[i][1] == task]) for task in tasks]
        cells += [f"{counts(runs)} of {len(runs)}", mean_final(runs)]
        for other in compare.values():
            same = [other[i] for i in ids if i in other]
            cells += [f"{counts(same)} of {len(same)}", mean_final(same)]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("grid", help="a benchmark folder with an aggregate results.json")
    parser.add_argument("--compare", nargs="*", default=[], metavar="LABEL=GRID", help="other grids, same runs")
    args = parser.parse_args()
    compare: dict[str, dict[str, dict[str, Any]]] = {}
    for item in args.compare:
        label, sep, path = item.partition("=")
        if not sep:
            parser.error(f"each --compare is LABEL=GRID, got {item!r}")
        compare[label] = load_runs(path)
    print("\n".join(table(load_runs(args.grid), compare)))


if __name__ == "__main__":
    main()
