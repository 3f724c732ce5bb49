"""The ``sb3-latent-bonus`` command line."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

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
    from sb3_latent_bonus.envs.stats import env_demo

    t0 = time.perf_counter()
    result: dict[str, Any] = env_demo(args.out, args.tasks, args.episodes, args.seed)
    print(f"ObjectPusher-v0, {args.tasks} tasks, 100-step episodes ({time.perf_counter() - t0:.1f} s)")
    print(f"{'policy':10s} {'episodes':>8s} {'o_0 moved':>10s} {'success':>8s} {'rewarded steps':>15s} {'return':>7s}")
    for name in ("random", "scripted"):
        s = result[name]
        print(
            f"{name:10s} {s.episodes:8d} {s.moved_fraction:10.1%} {s.success_fraction:8.2%} "
            f"{s.rewarded_step_fraction:15.2%} {s.mean_return:7.3f}"
        )
    print(f"frames: {result['frames'][0]} and {result['frames'][1]}")
    print(f"table:  {result['table']}")
    return 0


def _parse_factors(text: str) -> dict[str, slice | list[int]]:
    """``"o_0=0:2,pusher=14:16"`` -> {"o_0": slice(0, 2), "pusher": slice(14, 16)}."""
    out: dict[str, slice | list[int]] = {}
    for part in text.split(","):
        try:
            name, rng = part.split("=")
            start, stop = (int(v) for v in rng.split(":"))
        except ValueError:
            raise CLIError(f"--factors: expected NAME=START:STOP[,NAME=START:STOP...], got {part!r}") from None
        out[name.strip()] = slice(start, stop)
    return out


def cmd_collect(args: argparse.Namespace) -> int:
    """Solve N prior tasks of the pusher family and log every visited state with its task reward."""
    from sb3_latent_bonus.envs.collect import collect_prior_tasks

    split = task_split(args.tasks, 0, offset=args.offset)
    t0 = time.perf_counter()
    print(
        f"collecting {len(split.prior)} prior tasks ({args.method}, {args.steps or 'default'} steps each) "
        f"into {args.out}"
    )

    def report(r: object) -> None:
        print(
            f"  task {r.task_id:>4d}: {r.n_steps:>7d} steps, {r.rewarded_fraction:6.2%} rewarded"  # type: ignore[attr-defined]
            f"  ({r.seconds:.0f} s)",  # type: ignore[attr-defined]
            flush=True,
        )

    results = collect_prior_tasks(
        args.out,
        split.prior,
        steps_per_task=args.steps,
        method=args.method,
        n_jobs=args.jobs,
        seed=args.seed,
        progress=report,
        randomize_distractors=not args.fixed_layout,
    )
    mean = sum(r.rewarded_fraction for r in results) / len(results)
    print(
        f"done in {time.perf_counter() - t0:.0f} s; mean rewarded fraction {mean:.2%}; "
        f"summary: {Path(args.out) / 'collect_summary.json'}"
    )
    return 0


def cmd_train_encoder(args: argparse.Namespace) -> int:
    """Train the multi-headed reward encoder on a prior-task dataset."""
    from sb3_latent_bonus.experiments.pipeline import train_encoder_files

    try:
        hidden = tuple(int(h) for h in args.hidden.split(","))
    except ValueError:
        raise CLIError(f"--hidden: expected sizes like 64,64, got {args.hidden!r}") from None
    trained = train_encoder_files(
        args.data.split(",") if args.minari else args.data,
        args.out,
        minari=args.minari,
        inputs=args.inputs,
        latent_dim=args.latent_dim,
        hidden=hidden,
        epochs=args.epochs,
        steps_per_epoch=args.steps_per_epoch,
        patience=args.patience,
        seed=args.seed,
    )
    h = trained.history
    print(trained.dataset)
    print(f"trained in {h.seconds:.0f} s, best epoch {h.best_epoch + 1}, val loss {min(h.val_loss):.5f}")
    print(f"encoder: {trained.path}\nloss curves: {trained.loss_figure}")
    return 0


def cmd_export_minari(args: argparse.Namespace) -> int:
    """Write prior-task logs as local Minari datasets, one per task (needs the minari extra)."""
    from sb3_latent_bonus.minari_io import export_minari_logs

    datasets = export_minari_logs(args.data, args.dataset_id, author=args.author, data_format=args.data_format)
    from minari.storage.datasets_root_dir import get_dataset_path

    for d in datasets:
        print(f"{d.id}: {d.total_episodes} episodes, {d.total_steps} steps ({get_dataset_path(d.id)})")
    return 0


def cmd_inspect_encoder(args: argparse.Namespace) -> int:
    """Measure which state factors move z: sensitivity shares and probe R^2 (two views)."""
    from sb3_latent_bonus.experiments.pipeline import inspect_encoder_files

    report, png = inspect_encoder_files(
        args.encoder,
        args.data,
        factors=_parse_factors(args.factors) if args.factors else None,
        new_data=args.new_data,
        n_new_tasks=args.new_tasks,
        png=args.png,
        seed=args.seed,
    )
    if args.json:
        print(json.dumps(report.to_dict(), indent=1))
    else:
        print(report.table())
        print(f"figure: {png}")
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    """Train one method on a new task and write its run folder (config, CSV log, model, results).

    With --preset the run has exactly that preset's per-run settings (the run of its grid with
    this method, task and seed); with --config those of a benchmark config file over the
    preset's (as benchmark --config); flags given explicitly override them."""
    from dataclasses import replace

    from sb3_latent_bonus.experiments.benchmark import config_with, task_ids
    from sb3_latent_bonus.experiments.run import RunSpec, run_one

    overrides: dict[str, Any] = {}
    if args.beta_schedule:
        try:
            overrides["beta"] = json.loads(args.beta_schedule)
        except json.JSONDecodeError as exc:
            raise CLIError(
                f'--beta-schedule must be a JSON object, e.g. \'{{"type": "linear", ...}}\': {exc}'
            ) from None
    elif args.beta is not None:
        overrides["beta"] = args.beta
    for flag, key in (("steps", "total_steps"), ("success_threshold", "success_threshold"), ("algo", "algo")):
        if getattr(args, flag) is not None:
            overrides[key] = getattr(args, flag)
    if args.encoder and not Path(args.encoder).is_file():
        raise CLIError(f"--encoder: no such file: {args.encoder}")
    if args.preset or args.config:
        settings = _load_config_file(args.config) if args.config else {}
        try:
            config = config_with(args.preset or "quick", settings)
        except ValueError as exc:
            raise CLIError(f"--config: {exc}") from None
        if "algo" in overrides:
            config = replace(config, algo=overrides.pop("algo"))
        task = args.task if args.task is not None else task_ids(config.task_set, 1)[0]
        spec = replace(config.run_spec(args.method, task, args.seed, args.encoder), **overrides)
    else:
        task = args.task if args.task is not None else task_split(0, 1).new[0]
        spec = RunSpec(method=args.method, task_id=task, seed=args.seed, encoder=args.encoder, **overrides)
    out = Path(args.out) / spec.run_id
    print(f"training {spec.run_id} for {spec.total_steps:,} steps into {out}")
    results = run_one(spec, out, tensorboard=False if args.no_tensorboard else None)
    first = results["steps_to_first_success"]
    print(
        f"final success {results['final_success']:.1%} (episodes of the last {spec.window_steps} steps), "
        f"first success at {first if first is not None else 'never'}, {results['seconds']:.0f} s"
    )
    print(f"results: {out / 'results.json'}")
    return 0


def _load_config_file(path: str) -> dict[str, object]:
    file = Path(path)
    if not file.is_file():
        raise CLIError(f"--config: no such file: {path}")
    text = file.read_text()
    if file.suffix in (".yaml", ".yml"):
        import yaml

        data = yaml.safe_load(text)
    else:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise CLIError(f"--config: {path} is not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise CLIError(f"--config: {path} must hold a mapping of settings")
    return data


def _benchmark_config(args: argparse.Namespace) -> object:
    from sb3_latent_bonus.experiments.benchmark import config_with

    overrides: dict[str, object] = _load_config_file(args.config) if args.config else {}
    for flag, key in (("seeds", "seeds"), ("tasks", "n_new"), ("steps", "total_steps"), ("algo", "algo")):
        value = getattr(args, flag, None)
        if value is not None:
            overrides[key] = value
    if getattr(args, "methods", None):
        overrides["methods"] = args.methods.split(",")
    return config_with(args.preset, overrides)


def cmd_diagnose(args: argparse.Namespace) -> int:
    """Why did a run (not) solve its task? Filmstrips of its first successful training episode and
    of the trained policy, beside its per-rollout diagnostics (action std, success, the bonus's
    share of the rewards and advantages, bonus on/off, explained variance): RUN_DIR/diagnosis.png
    and diagnosis.json."""
    from sb3_latent_bonus.experiments.diagnose import diagnose_run

    run = Path(args.run_dir)
    if not run.is_dir():
        raise CLIError(f"RUN_DIR: no such folder: {run}")
    result = diagnose_run(run, episodes=args.episodes, out=args.out)
    print(
        f"{result['run_id']}: trained policy reaches the goal in {result['sampled_success']:.0%} of "
        f"{result['episodes']} sampled episodes, {result['mean_action_success']:.0%} with its mean action; "
        f"{result['clipped_action_fraction']:.0%} of sampled action entries are clipped"
    )
    print(f"figure: {result['figure']}")
    return 0


def cmd_record(args: argparse.Namespace) -> int:
    """Write an animated GIF of a run's trained policy on its task (RUN_DIR/policy.gif by
    default), one frame per env step."""
    from sb3_latent_bonus.experiments.diagnose import record_run

    run = Path(args.run_dir)
    if not run.is_dir():
        raise CLIError(f"RUN_DIR: no such folder: {run}")
    result = record_run(
        run, out=args.out, episodes=args.episodes, deterministic=args.deterministic, size=args.size, seed=args.seed
    )
    hits = sum(result["reached_goal"])
    print(f"{result['path']}: {result['frames']} frames, {hits} of {result['episodes']} episodes reach the goal")
    return 0


def cmd_benchmark(args: argparse.Namespace) -> int:
    """Run (or resume) the paper's comparison: every method on new tasks x seeds, aggregated."""
    from sb3_latent_bonus.experiments.benchmark import load_config, markdown_table, report_benchmark, run_benchmark

    if getattr(args, "report_only", False):
        summary = report_benchmark(load_config(args.out), args.out)
    else:
        summary = run_benchmark(
            _benchmark_config(args),  # type: ignore[arg-type]
            args.out,
            n_jobs=args.jobs,
            backend=args.backend,
            address=args.address,
            tensorboard=False if getattr(args, "no_tensorboard", False) else None,
        )

    print(markdown_table(summary))
    print(f"table:   {Path(args.out) / 'table.md'}\nfigure:  {Path(args.out) / 'success_curves.png'}")
    print(f"results: {Path(args.out) / 'results.json'}")
    return 0


def _print_exploration(result: dict[str, Any], prefix: str = "") -> None:
    for m, st in result["methods"].items():
        print(
            f"{prefix}{m:7s} object moved in {st['object_moved_fraction']:6.1%} of episodes "
            f"(mean over {st['n_policies']} policies; {st['policies_moving_object']} moved it in at least half), "
            f"mean displacement {st['mean_object_displacement']:.3f}, pusher path {st['mean_pusher_path_length']:.2f}"
        )


def cmd_demo(args: argparse.Namespace) -> int:
    """The whole method at small scale: prior tasks -> encoder -> ours vs oracle vs full state,
    then the paper's Appendix C with that encoder: where a bonus over z, over o_0 and over the
    full state take the pusher and the object when the bonus is the only reward (on the grid's
    new tasks, several seeds each)."""
    from sb3_latent_bonus.experiments.benchmark import PRESETS
    from sb3_latent_bonus.experiments.exploration import run_exploration

    args.preset, args.config, args.backend, args.address = "quick", None, "process", None
    t0 = time.perf_counter()
    code = cmd_benchmark(args)
    if code != 0:
        return code
    tasks = task_split(0, PRESETS["quick"].n_new).new
    print(
        f"[explore] pure exploration on tasks {', '.join(map(str, tasks))} x {args.explore_seeds} seeds: "
        f"a bonus over z, o_0 and the full state, {args.explore_steps} steps per policy"
    )
    out = Path(args.out) / "explore"
    result = run_exploration(
        out,
        tasks,
        args.explore_steps,
        encoder=str(Path(args.out) / "encoder.pt"),
        episodes=args.explore_episodes,
        seeds=args.explore_seeds,
        n_jobs=args.jobs,
    )
    _print_exploration(result, prefix="[explore] ")
    print(f"figure: {result['figure']}")
    print(f"demo finished in {time.perf_counter() - t0:.0f} s")
    return 0


def cmd_explore(args: argparse.Namespace) -> int:
    """The paper's Appendix C: pure-exploration policies over o_0, z and the full state, and
    100 trajectories of each (pusher and object)."""
    from sb3_latent_bonus.experiments.exploration import run_exploration

    if args.encoder and not Path(args.encoder).is_file():
        raise CLIError(f"--encoder: no such file: {args.encoder}")
    tasks = args.task if args.task is not None else [task_split(0, 1).new[0]]
    result = run_exploration(
        args.out,
        tasks,
        args.steps,
        encoder=args.encoder,
        episodes=args.episodes,
        seed=args.seed,
        gif=args.gif,
        seeds=args.seeds,
        n_jobs=args.jobs,
    )
    _print_exploration(result)
    print(f"figure: {result['figure']}\nresults: {Path(args.out) / 'exploration.json'}")
    if result.get("animation"):
        print(f"animation: {result['animation']}")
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

    collect = sub.add_parser(
        "collect", help="solve N prior tasks and log their rollouts", description=cmd_collect.__doc__
    )
    collect.add_argument("--out", default="runs/prior", help="dataset folder (default: runs/prior)")
    collect.add_argument("--tasks", type=_positive_int, default=10, help="number of prior tasks (default: 10)")
    collect.add_argument("--offset", type=int, default=0, help="first prior-task id (default: 0)")
    collect.add_argument(
        "--method", choices=["ppo", "scripted"], default="scripted", help="how tasks are solved (default: scripted)"
    )
    collect.add_argument(
        "--steps", type=_positive_int, default=None, help="steps per task (default: 120k ppo, 100k scripted)"
    )
    collect.add_argument("--jobs", type=_positive_int, default=None, help="parallel processes (default: CPU count)")
    collect.add_argument("--fixed-layout", action="store_true", help="keep each task's distractor layout fixed")
    collect.add_argument("--seed", type=int, default=0, help="base seed (default: 0)")
    collect.set_defaults(func=cmd_collect)

    train = sub.add_parser(
        "train-encoder", help="train the multi-headed reward encoder", description=cmd_train_encoder.__doc__
    )
    train.add_argument("data", help="prior-task dataset folder (from collect)")
    train.add_argument("--out", default="runs/encoder.pt", help="encoder file (default: runs/encoder.pt)")
    train.add_argument("--latent-dim", type=_positive_int, default=4, help="size p of z (default: 4)")
    train.add_argument(
        "--inputs",
        default="no-goal",
        help="observation entries the encoder reads: all, no-FACTOR (default no-goal: all but the logs' goal "
        "factor) or indices like 0:16,18",
    )
    train.add_argument("--hidden", default="64,64", help="shared hidden layer sizes (default: 64,64)")
    train.add_argument("--epochs", type=_positive_int, default=60, help="maximum epochs (default: 60)")
    train.add_argument(
        "--steps-per-epoch", type=_positive_int, default=200, help="gradient steps per epoch (default: 200)"
    )
    train.add_argument(
        "--patience", type=_positive_int, default=10, help="early-stopping patience in epochs (default: 10)"
    )
    train.add_argument("--seed", type=int, default=0, help="seed (default: 0)")
    train.add_argument(
        "--minari",
        action="store_true",
        help="DATA is a comma-separated list of local Minari dataset ids or folders, one per task",
    )
    train.set_defaults(func=cmd_train_encoder)

    exp = sub.add_parser(
        "export-minari", help="write prior-task logs as Minari datasets", description=cmd_export_minari.__doc__
    )
    exp.add_argument("data", help="a task log folder or a folder of them (from collect or RolloutLogger)")
    exp.add_argument(
        "--dataset-id",
        default="sb3-latent-bonus/{name}-v0",
        help="Minari id template; {name} is the log folder's name, {task_id} its task id "
        "(default: sb3-latent-bonus/{name}-v0)",
    )
    exp.add_argument("--author", default=None, help="author stored in the datasets' metadata")
    exp.add_argument(
        "--data-format", choices=["hdf5", "arrow"], default=None, help="Minari storage format (default: Minari's, hdf5)"
    )
    exp.set_defaults(func=cmd_export_minari)

    insp = sub.add_parser(
        "inspect-encoder", help="measure which state factors z encodes", description=cmd_inspect_encoder.__doc__
    )
    insp.add_argument("encoder", help="encoder file (from train-encoder)")
    insp.add_argument("data", help="the prior-task dataset it was trained on (its validation split is used)")
    insp.add_argument(
        "--new-data", default=None, help="rollout logs of held-out new tasks (default: scripted rollouts)"
    )
    insp.add_argument("--new-tasks", type=_positive_int, default=5, help="new tasks to roll out (default: 5)")
    insp.add_argument(
        "--factors", default=None, help="NAME=START:STOP,... (default: the factors the logs' manifests name)"
    )
    insp.add_argument("--png", default=None, help="figure path (default: beside the encoder)")
    insp.add_argument("--json", action="store_true", help="print a JSON object with one entry per factor")
    insp.add_argument("--seed", type=int, default=0, help="seed of the rollouts (default: 0)")
    insp.set_defaults(func=cmd_inspect_encoder)

    from sb3_latent_bonus.experiments.benchmark import PRESETS
    from sb3_latent_bonus.experiments.run import ALGOS, METHODS

    tr = sub.add_parser("train", help="train one method on a new task", description=cmd_train.__doc__)
    tr.add_argument("--method", choices=METHODS, required=True, help=", ".join(METHODS) + " (latent is ours)")
    tr.add_argument(
        "--preset",
        choices=list(PRESETS),
        default=None,
        help="use the per-run settings of this benchmark preset (its grid's run for --method, --task, --seed)",
    )
    tr.add_argument(
        "--config",
        default=None,
        help="YAML or JSON benchmark config file: its grid's run (the file's settings over --preset's, "
        "the quick preset's without --preset; e.g. examples/paper_gsde4_then_gaussian_500k.yaml)",
    )
    tr.add_argument("--algo", choices=ALGOS, default=None, help="trpo (default, the paper's) or ppo")
    tr.add_argument("--encoder", default=None, help="encoder file, for --method latent")
    tr.add_argument(
        "--task", type=int, default=None, help="task id (default: the first new task, or the config's first task)"
    )
    tr.add_argument(
        "--steps",
        type=_positive_int,
        default=None,
        help="training steps (default: 200000, or the preset's or config file's)",
    )
    tr.add_argument("--beta", type=float, default=None, help="bonus weight (default: 0.1, or the preset's)")
    tr.add_argument(
        "--beta-schedule", default=None, help='JSON schedule, e.g. {"type": "linear", "beta": 0.1, "iterations": 100}'
    )
    tr.add_argument(
        "--success-threshold",
        type=float,
        default=None,
        help="switch the bonus off at this success rate (default: never, or the preset's)",
    )
    tr.add_argument("--out", default="runs/train", help="parent folder of the run folder (default: runs/train)")
    tr.add_argument(
        "--no-tensorboard",
        action="store_true",
        help="no TensorBoard event files (written to RUN/tb when the tensorboard package is installed)",
    )
    tr.add_argument("--seed", type=int, default=0, help="run seed (default: 0)")
    tr.set_defaults(func=cmd_train)

    bench = sub.add_parser("benchmark", help="the paper's comparison, resumable", description=cmd_benchmark.__doc__)
    bench.add_argument(
        "--preset",
        choices=list(PRESETS),
        default="quick",
        help="quick: minutes (default); paper: TRPO, 10 tasks x 5 seeds x 7 methods, about 2 h 10 min on 2 cores; "
        "paper-ppo: the same grid with PPO",
    )
    bench.add_argument("--config", default=None, help="YAML or JSON file of settings (override the preset)")
    bench.add_argument("--out", default=None, help="output folder (default: runs/benchmark-PRESET)")
    bench.add_argument(
        "--no-tensorboard",
        action="store_true",
        help="no TensorBoard event files (each run writes runs/RUN/tb when tensorboard is installed)",
    )
    bench.add_argument("--seeds", type=_positive_int, default=None, help="seeds per new task")
    bench.add_argument("--tasks", type=_positive_int, default=None, help="number of new tasks")
    bench.add_argument("--steps", type=_positive_int, default=None, help="training steps per run")
    bench.add_argument("--methods", default=None, help="comma-separated, from " + ",".join(METHODS))
    bench.add_argument("--algo", choices=ALGOS, default=None, help="override the preset's algorithm")
    bench.add_argument("--jobs", type=_positive_int, default=None, help="parallel runs (default: CPU count)")
    bench.add_argument(
        "--backend",
        choices=["process", "ray"],
        default="process",
        help="process: local processes (default); ray: Ray tasks on a local instance or on --address",
    )
    bench.add_argument(
        "--address", default=None, help="Ray cluster address, e.g. HEAD:6379 (with --backend ray; default: local Ray)"
    )
    bench.add_argument(
        "--report-only",
        action="store_true",
        help="aggregate the finished runs of --out (its own config.json; complete tasks only) and run nothing",
    )
    bench.set_defaults(func=cmd_benchmark)

    diag = sub.add_parser("diagnose", help="filmstrips and diagnostics of one run", description=cmd_diagnose.__doc__)
    diag.add_argument("run_dir", metavar="RUN_DIR", help="a run folder (train --out ..., or runs/ of a benchmark)")
    diag.add_argument("--episodes", type=_positive_int, default=20, help="policy episodes per mode (default: 20)")
    diag.add_argument("--out", default=None, help="folder of diagnosis.png/json (default: RUN_DIR)")
    diag.set_defaults(func=cmd_diagnose)

    rec = sub.add_parser("record", help="a GIF of a run's trained policy", description=cmd_record.__doc__)
    rec.add_argument("run_dir", metavar="RUN_DIR", help="a run folder (train --out ..., or runs/ of a benchmark)")
    rec.add_argument("--out", default=None, help="the GIF's path (default: RUN_DIR/policy.gif)")
    rec.add_argument("--episodes", type=_positive_int, default=1, help="episodes, one after the other (default: 1)")
    rec.add_argument("--deterministic", action="store_true", help="the policy's mean action, not sampled actions")
    rec.add_argument("--size", type=_positive_int, default=256, help="frame side in pixels (default: 256)")
    rec.add_argument("--seed", type=int, default=0, help="seed of the first episode (default: 0)")
    rec.set_defaults(func=cmd_record)

    ex = sub.add_parser("explore", help="Appendix C: pure-exploration trajectories", description=cmd_explore.__doc__)
    ex.add_argument("--encoder", default=None, help="encoder file (adds the z policy)")
    ex.add_argument("--task", type=int, nargs="+", default=None, help="new-task id(s) (default: the first new task)")
    ex.add_argument("--steps", type=_positive_int, default=100_000, help="training steps per policy (default: 100000)")
    ex.add_argument("--episodes", type=_positive_int, default=100, help="trajectories per policy (default: 100)")
    ex.add_argument("--out", default="runs/explore", help="output folder (default: runs/explore)")
    ex.add_argument("--seed", type=int, default=0, help="first seed (default: 0)")
    ex.add_argument(
        "--seeds",
        type=_positive_int,
        default=1,
        help="policies per method and task, seeds SEED, SEED+1, ... (default: 1)",
    )
    ex.add_argument("--jobs", type=_positive_int, default=1, help="policies trained at once (default: 1)")
    ex.add_argument(
        "--gif", action="store_true", help="also write exploration.gif: one episode per policy, side by side"
    )
    ex.set_defaults(func=cmd_explore)

    demo = sub.add_parser(
        "demo", help="the end-to-end demo (quick preset, a few minutes)", description=cmd_demo.__doc__
    )
    demo.add_argument("--out", default="runs/demo", help="output folder (default: runs/demo)")
    demo.add_argument("--jobs", type=_positive_int, default=None, help="parallel runs (default: CPU count)")
    demo.add_argument(
        "--explore-steps",
        type=_positive_int,
        default=100_000,
        help="training steps of each pure-exploration policy (default: 100000)",
    )
    demo.add_argument(
        "--explore-episodes", type=_positive_int, default=100, help="trajectories per policy (default: 100)"
    )
    demo.add_argument(
        "--explore-seeds",
        type=_positive_int,
        default=3,
        help="pure-exploration policies per method and task, on the grid's new tasks (default: 3)",
    )
    demo.set_defaults(func=cmd_demo)
    return parser


#: the subcommands whose --out is a folder they write into (checked before any long work).
FOLDER_OUTPUTS = ("env-demo", "collect", "train", "benchmark", "explore", "demo", "diagnose")


def _check_writable_folder(path: Path) -> None:
    from sb3_latent_bonus.experiments.pipeline import check_writable

    if path.exists() and not path.is_dir():
        raise CLIError(f"--out: {path} is a file; give a folder")
    check_writable(path / ".sb3-latent-bonus", "--out")  # creates the folder, writes a probe


def _check_output(args: argparse.Namespace) -> None:
    """Refuse an --out that cannot be written before the command's long work starts."""
    out = getattr(args, "out", None)
    if out is None or getattr(args, "report_only", False):
        return
    if args.command in FOLDER_OUTPUTS:
        _check_writable_folder(Path(out))
    elif args.command == "record":
        _check_writable_folder(Path(out).parent)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sb3-latent-bonus`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command == "benchmark" and args.out is None:
        args.out = f"runs/benchmark-{args.preset}"
    try:
        _check_output(args)
        return int(args.func(args))
    except (CLIError, ValueError, FileNotFoundError, ImportError) as exc:
        # ImportError: an optional extra is missing; its message names the pip install
        print(f"sb3-latent-bonus {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except (FileExistsError, NotADirectoryError, IsADirectoryError, PermissionError) as exc:
        # e.g. --out names a file where a folder must go: say which path, not a traceback
        where = f": {exc.filename}" if exc.filename else ""
        print(
            f"sb3-latent-bonus {args.command}: error: {exc.strerror or exc}{where} (check --out and the paths given)",
            file=sys.stderr,
        )
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader of stdout went away (``... | head``): stop quietly, as Unix tools do.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
