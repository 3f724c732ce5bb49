"""What do a grid's final policies do with the object of interest? For every run folder of a
grid that still holds its ``model.zip`` (a local ``runs/`` folder: the committed results keep
only ``results.json``), roll the final policy out, sampling its actions, and measure per episode:

- ``moved``: whether :math:`o_0` moved more than 0.05 from where it started;
- ``displacement``: the largest distance :math:`o_0` got from its start;
- ``closer``: how much closer to the goal :math:`o_0` got than at the start (0 if never);
- ``pusher path``: the length of the pusher's path.

Per run: the fraction of episodes that moved :math:`o_0`, the medians of the others, the spread of
:math:`o_0`'s end positions over the episodes (their root-mean-square distance from their mean:
near 0 only when every episode leaves it at the same place), the fraction of episodes that
reached the goal, and the fraction that reached it with the policy's mean action instead
(``mean reached``, from the same starts). Prints, per method and whether the run ever reached the
goal in training, the median of each over the runs; per method, how many runs are solved (final
success >= 0.8), how many final policies' mean action reaches the goal (in most episodes), and
how many both; then the medians per task (``--per-run``: every run's row too).

    python benchmarks/final_pushes.py runs/conv16/reference_262144 [--episodes 10] [--per-run]

A policy with gSDE draws its noise at every episode's start and every ``sde_sample_freq`` steps (see
:func:`~sb3_latent_bonus.experiments.diagnose.policy_episodes`).

Episode ``k`` starts from ``reset(seed=k)`` and the policy's sampling is seeded per run, so the
figures repeat exactly. SB3 unpickles ``model.zip``: read only runs you trust.
"""

from __future__ import annotations

import argparse
import json
import statistics
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch

from sb3_latent_bonus.envs.tasks import PusherLayout
from sb3_latent_bonus.experiments.diagnose import load_run, policy_episodes

MOVED = 0.05
SOLVED = 0.8  # a run is solved at this final success (issue 11's bar)
KEYS = ("moved", "displacement", "closer", "end spread", "pusher path", "reached", "mean reached")


def run_figures(run_dir: Path, episodes: int) -> dict[str, float]:
    """The figures above for one finished run folder."""
    torch.manual_seed(0)
    _, model, env = load_run(run_dir)
    try:
        trajectories, reached, _ = policy_episodes(model, env, episodes, deterministic=False)
        _, mean_reached, _ = policy_episodes(model, env, episodes, deterministic=True)
    finally:
        env.close()
    layout = PusherLayout.from_obs_dim(trajectories[0].shape[1])
    objs = [t[:, layout.interest] for t in trajectories]
    pushers = [t[:, layout.pusher] for t in trajectories]
    goal = trajectories[0][0, layout.goal]
    disp = [float(np.max(np.linalg.norm(o - o[0], axis=1))) for o in objs]
    closer = [float(np.linalg.norm(o[0] - goal) - np.min(np.linalg.norm(o - goal, axis=1))) for o in objs]
    path = [float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))) for p in pushers]
    ends = np.array([o[-1] for o in objs])
    return {
        "moved": float(np.mean([d > MOVED for d in disp])),
        "displacement": statistics.median(disp),
        "closer": statistics.median(closer),
        "end spread": float(np.sqrt(np.sum(ends.var(axis=0)))),
        "pusher path": statistics.median(path),
        "reached": float(np.mean(reached)),
        "mean reached": float(np.mean(mean_reached)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("grid", type=Path, help="a benchmark --out folder whose runs/ hold model.zip")
    parser.add_argument("--episodes", type=int, default=10, help="episodes per run (default 10)")
    parser.add_argument("--per-run", action="store_true", help="also print every run's figures")
    args = parser.parse_args()
    if args.episodes < 2:
        parser.error("--episodes must be >= 2 (the end spread needs two episodes)")
    torch.set_num_threads(1)
    groups: dict[tuple[str, bool], list[dict[str, float]]] = defaultdict(list)
    per_task: dict[tuple[str, bool, int], list[dict[str, float]]] = defaultdict(list)
    counts: dict[str, list[int]] = defaultdict(lambda: [0, 0, 0, 0])  # runs, solved, mean reached, both
    rows_per_run: list[tuple[str, dict[str, float]]] = []
    runs = sorted(p.parent for p in args.grid.glob("runs/*/model.zip"))
    if not runs:
        parser.error(f"no runs/*/model.zip under {args.grid}: pass a local benchmark --out folder")
    for i, run in enumerate(runs, 1):
        result = json.loads((run / "results.json").read_text())
        result = result["runs"][0] if "runs" in result else result
        method = result["run_id"].split("-")[1]
        found = result["steps_to_first_success"] is not None
        figures = run_figures(run, args.episodes)
        solved, mean_hit = result["final_success"] >= SOLVED, figures["mean reached"] > 0.5
        for k, hit in enumerate((True, solved, mean_hit, solved and mean_hit)):
            counts[method][k] += int(hit)
        groups[(method, found)].append(figures)
        per_task[(method, found, int(result["run_id"].split("-")[2].removeprefix("task")))].append(figures)
        rows_per_run.append((f"{result['run_id']} | {'yes' if found else 'no'}", figures))
        print(f"[{i}/{len(runs)}] {run.name}", flush=True)
    print(f"\nfinal policies, {args.episodes} episodes each; medians over the runs\n")
    print("| method | reached the goal in training | runs | " + " | ".join(KEYS) + " |")
    print("|---" * (len(KEYS) + 3) + "|")
    for (method, found), rows in sorted(groups.items()):
        print(f"| {method} | {'yes' if found else 'no'} | {len(rows)} | {_cells(rows)} |")
    print(f"\nruns solved (final success >= {SOLVED}) and runs whose mean action reaches the goal (most episodes)\n")
    print("| method | runs | solved | mean action reaches the goal | both |")
    print("|---|---|---|---|---|")
    for method, (n, solved, mean_hit, both) in sorted(counts.items()):
        print(f"| {method} | {n} | {solved} | {mean_hit} | {both} |")
    print("\nper task\n")
    print("| method | reached the goal in training | task | runs | " + " | ".join(KEYS) + " |")
    print("|---" * (len(KEYS) + 4) + "|")
    for (method, found, task), rows in sorted(per_task.items()):
        print(f"| {method} | {'yes' if found else 'no'} | {task:,} | {len(rows)} | {_cells(rows)} |")
    if args.per_run:
        print("\nper run\n")
        print("| run | reached the goal in training | " + " | ".join(KEYS) + " |")
        print("|---" * (len(KEYS) + 2) + "|")
        for name, figures in rows_per_run:
            print(f"| {name} | {_cells([figures])} |")


def _cells(rows: list[dict[str, float]]) -> str:
    """The median over ``rows`` of each figure, as table cells."""
    return " | ".join(f"{statistics.median(r[k] for r in rows):.3f}" for k in KEYS)


if __name__ == "__main__":
    main()
