"""Two grids compared run by run: the runs (same method, task and seed) that both finished.

    python benchmarks/paired.py BASELINE_FOLDER CHANGED_FOLDER [--runs] [--label "self-imitation"]
    python benchmarks/paired.py BASELINE CHANGED --label L [--compare LABEL=FOLDER ...] [--png pairs.png]

A folder is a ``benchmark --out`` folder (``runs/<run_id>/results.json``) or a committed results
folder (``<run_id>/results.json``). Prints, per method, the paired runs' mean final success
without / with the change, the runs solved (final success >= 0.8), the runs that ever reached the
goal, and how many runs have their first success at the same step in both (a change that acts
only after the first success, such as self-imitation, must give all of them), and of the runs
that reached the goal in both, how many end higher / lower with the change (by more than
``MARGIN``) and their mean change. ``--runs`` also prints every pair.

``--compare LABEL=FOLDER`` compares more changed folders with the same baseline, one table each
(a second draw of the baseline itself, e.g. the same grid run again with code that differs only
by float rounding, gives the pairs' noise floor). ``--png`` draws one panel per comparison: each
pair that reached the goal in both, final success without (x) against with (y) the change.
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path
from typing import Any

METHOD_ORDER = ("latent", "oracle", "full", "action_entropy", "none", "rnd", "re3")
#: a pair's final success differs when it moves by more than this.
MARGIN = 0.02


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


def found_in_both(a: dict[str, dict[str, Any]], b: dict[str, dict[str, Any]], ids: list[str]) -> list[str]:
    """The runs of ``ids`` that reached the goal in both ``a`` and ``b``."""
    return [k for k in ids if a[k]["steps_to_first_success"] is not None and b[k]["steps_to_first_success"] is not None]


def pair_shift(a: dict[str, dict[str, Any]], b: dict[str, dict[str, Any]], ids: list[str]) -> tuple[int, int, float]:
    """Of ``ids``: how many end higher and lower in ``b`` than in ``a`` (by more than
    :data:`MARGIN`), and the mean change of their final success (0 for none)."""
    # rounded: a move of exactly MARGIN (0.91 -> 0.93) is level, whatever the float error
    diffs = [round(float(b[k]["final_success"]) - float(a[k]["final_success"]), 9) for k in ids]
    higher = sum(d > MARGIN for d in diffs)
    lower = sum(d < -MARGIN for d in diffs)
    return higher, lower, sum(diffs) / len(diffs) if diffs else 0.0


def by_method(a: dict[str, dict[str, Any]], b: dict[str, dict[str, Any]]) -> dict[str, list[str]]:
    """The run ids both folders finished, by method, in :data:`METHOD_ORDER`."""
    grouped: dict[str, list[str]] = defaultdict(list)
    for run_id in sorted(set(a) & set(b)):
        grouped[a[run_id]["spec"]["method"]].append(run_id)
    order = [m for m in METHOD_ORDER if m in grouped] + sorted(set(grouped) - set(METHOD_ORDER))
    return {m: grouped[m] for m in order}


def print_table(a: dict[str, dict[str, Any]], b: dict[str, dict[str, Any]], label: str, runs: bool) -> None:
    """The comparison of one changed folder ``b`` with the baseline ``a``, as markdown."""
    print(
        f"| method | runs | mean final success, without / with {label} | solved (>= 0.8) "
        "| ever reached the goal | same first success | found in both: higher / lower | mean change |"
    )
    print("|---|---|---|---|---|---|---|---|")
    groups = by_method(a, b)
    for method, ids in groups.items():
        fa = [float(a[k]["final_success"]) for k in ids]
        fb = [float(b[k]["final_success"]) for k in ids]
        reached_a = sum(a[k]["steps_to_first_success"] is not None for k in ids)
        reached_b = sum(b[k]["steps_to_first_success"] is not None for k in ids)
        same = sum(a[k]["steps_to_first_success"] == b[k]["steps_to_first_success"] for k in ids)
        both = found_in_both(a, b, ids)
        higher, lower, change = pair_shift(a, b, both)
        print(
            f"| {method} | {len(ids)} | {sum(fa) / len(ids):.3f} / {sum(fb) / len(ids):.3f} "
            f"| {sum(v >= 0.8 for v in fa)} / {sum(v >= 0.8 for v in fb)} | {reached_a} / {reached_b} "
            f"| {same} of {len(ids)} | {higher} / {lower} of {len(both)} | {change:+.3f} |"
        )
    if runs:
        print("\n| run | final success, without / with | first success, without / with |")
        print("|---|---|---|")
        for ids in groups.values():
            for k in ids:
                print(
                    f"| {k} | {a[k]['final_success']:.2f} / {b[k]['final_success']:.2f} "
                    f"| {a[k]['steps_to_first_success']} / {b[k]['steps_to_first_success']} |"
                )


def plot_pairs(a: dict[str, dict[str, Any]], changed: list[tuple[str, dict[str, dict[str, Any]]]], png: str) -> None:
    """One panel per changed folder: the pairs found in both, final success without / with."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(changed), figsize=(4.2 * len(changed), 4.4), squeeze=False)
    for ax, (label, b) in zip(axes[0], changed):
        ax.plot([0, 1], [0, 1], color="0.7", lw=1)
        lines = []
        for i, (method, ids) in enumerate(by_method(a, b).items()):
            both = found_in_both(a, b, ids)
            higher, lower, change = pair_shift(a, b, both)
            xs = [float(a[k]["final_success"]) for k in both]
            ys = [float(b[k]["final_success"]) for k in both]
            ax.scatter(xs, ys, s=18, color=f"C{i}", alpha=0.8, label=f"{method}: {higher} up / {lower} down")
            lines.append(f"{method} {change:+.3f}")
        ax.set_title(f"{label}\nmean change: {', '.join(lines)}", fontsize=9)
        ax.set_xlim(-0.03, 1.03)
        ax.set_ylim(-0.03, 1.03)
        ax.set_xlabel("final success, baseline")
        ax.set_ylabel("final success, changed")
        ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    print(f"\nfigure: {png}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("baseline")
    parser.add_argument("changed")
    parser.add_argument("--label", default="the change", help="what the second grid changes, for the header")
    parser.add_argument("--runs", action="store_true", help="also print every pair")
    parser.add_argument("--compare", nargs="*", default=[], metavar="LABEL=FOLDER", help="more changed folders")
    parser.add_argument("--png", help="draw the pairs found in both, one panel per comparison")
    args = parser.parse_args()
    a = load_runs(args.baseline)
    changed = [(args.label, load_runs(args.changed))]
    for item in args.compare:
        label, sep, folder = item.partition("=")
        if not sep:
            raise SystemExit(f"--compare takes LABEL=FOLDER, got {item!r}")
        changed.append((label, load_runs(folder)))
    for label, b in changed:
        print(f"\n{len(set(a) & set(b))} paired runs ({len(a)} in {args.baseline}, {len(b)} with {label})\n")
        print_table(a, b, label, args.runs)
    if args.png:
        plot_pairs(a, changed, args.png)


if __name__ == "__main__":
    main()
