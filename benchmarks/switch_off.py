"""Does the bonus's switch-off decide conversion? For every finished run of a grid folder whose
method has a switchable state bonus and that ever reached the goal: was the bonus still on at
the end (``bonus/on`` of the last row of ``progress.csv``), and what final success did it reach.

    python benchmarks/switch_off.py runs/paper-ppo-0.4 [runs/paper-0.3 ...]

Prints, per grid and method, the runs that found the reward split by bonus on/off at the end:
count, mean final success, runs solved (final success >= 0.8). Needs the run folders' own
``progress.csv`` (the committed results keep only ``results.json``).
"""

from __future__ import annotations

import argparse
import csv
import json
from collections import defaultdict
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("grids", nargs="+", help="benchmark --out folders")
    args = parser.parse_args()
    print("| grid | method | bonus at the end | runs that found the reward | mean final success | solved |")
    print("|---|---|---|---|---|---|")
    for grid in args.grids:
        split: dict[tuple[str, str], list[float]] = defaultdict(list)
        for run in sorted(Path(grid, "runs").iterdir()):
            results, progress = run / "results.json", run / "progress.csv"
            if not (results.is_file() and progress.is_file()):
                continue
            r = json.loads(results.read_text())
            first = r.get("steps_to_first_success")
            if first is None or first >= r["spec"]["total_steps"]:
                continue
            with progress.open() as f:
                rows = list(csv.DictReader(f))
            on = rows[-1].get("bonus/on", "") if rows else ""
            if on == "":
                continue  # no switchable state bonus (none, action entropy)
            split[(r["spec"]["method"], "on" if float(on) else "off")].append(float(r["final_success"]))
        for (method, state), values in sorted(split.items()):
            solved = sum(v >= 0.8 for v in values)
            mean = sum(values) / len(values)
            print(f"| {grid} | {method} | {state} | {len(values)} | {mean:.3f} | {solved} |")


if __name__ == "__main__":
    main()
