"""The ``sb3-latent-bonus`` command line."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from sb3_latent_bonus.envs.scripted import ScriptedPusher
from sb3_latent_bonus.envs.stats import policy_stats, save_filmstrip
from sb3_latent_bonus.envs.tasks import task_split


class CLIError(Exception):
    """A user error: printed as one line, exit status 2, no traceback."""


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def cmd_env_demo(args: argparse.Namespace) -> int:
    """Render a random and a scripted episode and print random-policy statistics."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    tasks = task_split(args.tasks, 0).prior
    random_png = save_filmstrip(out / "random_policy.png", task_id=tasks[0], seed=args.seed)
    scripted = ScriptedPusher(noise=0.1, seed=args.seed)
    scripted_png = save_filmstrip(out / "scripted_policy.png", task_id=tasks[0], seed=args.seed, policy=scripted)
    stats = policy_stats(tasks, episodes_per_task=args.episodes, seed=args.seed)
    scripted_stats = policy_stats(
        tasks, episodes_per_task=max(1, args.episodes // 10), seed=args.seed, policy=ScriptedPusher(seed=args.seed)
    )
    result = {"random_policy": stats.to_dict(), "scripted_policy": scripted_stats.to_dict()}
    (out / "policy_stats.json").write_text(json.dumps(result, indent=2) + "\n")
    print(f"ObjectPusher-v0, {len(tasks)} tasks, 100-step episodes ({time.perf_counter() - t0:.1f} s)")
    print(f"{'policy':10s} {'episodes':>8s} {'o_0 moved':>10s} {'success':>8s} {'rewarded steps':>15s} {'return':>7s}")
    for name, s in (("random", stats), ("scripted", scripted_stats)):
        print(
            f"{name:10s} {s.episodes:8d} {s.moved_fraction:10.1%} {s.success_fraction:8.2%} "
            f"{s.rewarded_step_fraction:15.2%} {s.mean_return:7.3f}"
        )
    print(f"frames: {random_png} and {scripted_png}")
    print(f"table:  {out / 'policy_stats.json'}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``sb3-latent-bonus``."""
    parser = argparse.ArgumentParser(
        prog="sb3-latent-bonus",
        description="Latent entropy exploration bonuses for Stable-Baselines3.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    env_demo = sub.add_parser(
        "env-demo",
        help="render a few frames of the pusher env and print random-policy statistics",
        description=cmd_env_demo.__doc__,
    )
    env_demo.add_argument("--out", default="runs/env-demo", help="output folder (default: runs/env-demo)")
    env_demo.add_argument("--tasks", type=_positive_int, default=10, help="number of tasks (default: 10)")
    env_demo.add_argument("--episodes", type=_positive_int, default=100, help="random episodes per task (default: 100)")
    env_demo.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    env_demo.set_defaults(func=cmd_env_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sb3-latent-bonus`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except (CLIError, ValueError, FileNotFoundError) as exc:
        print(f"sb3-latent-bonus {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
