"""Two grids compared run by run: the runs (same method, task and seed) that both finished.

    python benchmarks/paired.py BASELINE_FOLDER CHANGED_FOLDER [--runs] [--label "self-imitation"]

A folder is a ``benchmark --out`` folder (``runs/<run_id>/results.json``) or a committed results
folder (``<run_id>/results.json``). Prints, per method, the paired runs' mean final success
without / with the change, the runs solved (final success >= 0.8), the runs that ever reached the
goal, and how many runs have their first success at the same step in both (a change that acts
only after the first success, such as self-imitation, must give all of them). ``--runs`` also
prints every pair.
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path
from typing import Any

METHOD_ORDER = ("latent", "oracle", "full", "action_entropy", "none", "rnd", "re3")


def load_runs(folder: str) -> dict[str, dict[str, Any]]:
    """Every finished run's ``results.json`` under ``folder``, by run id."""
    root = Path(folder)
    files = [*root.glob("runs/*/results.json"), *root.glob("*/results.json")]
    runs = {}
    for file in files:
        result = json.loads(file.read_text())
        if "run_id" in result and "spec" in result:
            runs[result["run_id"]] = result
    if not runs:
        raise SystemExit(f"no run results under {folder!r}: pass a benchmark --out folder or a results folder")
    return runs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("baseline")
    parser.add_argument("changed")
    parser.add_argument("--label", default="the change", help="what the second grid changes, for the header")
    parser.add_argument("--runs", action="store_true", help="also print every pair")
    args = parser.parse_args()
    a, b = load_runs(args.baseline), load_runs(args.changed)
    common = sorted(set(a) & set(b))
    by_method: dict[str, list[str]] = defaultdict(list)
    for run_id in common:
        by_method[a[run_id]["spec"]["method"]].append(run_id)
    print(f"{len(common)} paired runs ({len(a)} in {args.baseline}, {len(b)} in {args.changed})\n")
    print(
        f"| method | runs | mean final success, without / with {args.label} | solved (>= 0.8) "
        "| ever reached the goal | same first success |"
    )
    print("|---|---|---|---|---|---|")
    methods = [m for m in METHOD_ORDER if m in by_method] + sorted(set(by_method) - set(METHOD_ORDER))
    for method in methods:
        ids = by_method[method]
        fa = [float(a[k]["final_success"]) for k in ids]
        fb = [float(b[k]["final_success"]) for k in ids]
        reached_a = sum(a[k]["steps_to_first_success"] is not None for k in ids)
        reached_b = sum(b[k]["steps_to_first_success"] is not None for k in ids)
        same = sum(a[k]["steps_to_first_success"] == b[k]["steps_to_first_success"] for k in ids)
        print(
            f"| {method} | {len(ids)} | {sum(fa) / len(ids):.2f} / {sum(fb) / len(ids):.2f} "
            f"| {sum(v >= 0.8 for v in fa)} / {sum(v >= 0.8 for v in fb)} | {reached_a} / {reached_b} "
            f"| {same} of {len(ids)} |"
        )
    if args.runs:
        print("\n| run | final success, without / with | first success, without / with |")
        print("|---|---|---|")
        for k in common:
            print(
                f"| {k} | {a[k]['final_success']:.2f} / {b[k]['final_success']:.2f} "
                f"| {a[k]['steps_to_first_success']} / {b[k]['steps_to_first_success']} |"
            )


if __name__ == "__main__":
    main()
