"""Training throughput: one run of the ``paper`` preset's settings next to one of the settings the
presets had before version 0.2 and one of the opt-in faster settings
(:data:`~sb3_latent_bonus.experiments.run.FAST_SETTINGS`), for TRPO and for PPO, with the latent
bonus on.

    python benchmarks/train_speed.py [--steps 163840] [--rounds 2] [--encoder ENC] [--algos trpo ppo] [--jobs 1]

All settings run the same code (``run_one``) on the same validation task and seed, interleaved
``--rounds`` times in this one process; the figure is env steps per second (a run's own timer,
from building its env to its results), the median over the rounds, and its ratio to the
settings before 0.2. Without ``--encoder`` it uses the paper grid's encoder
committed in ``docs/results/paper-ppo``.

With ``--jobs N`` every measurement is N copies of the same run at once in N worker processes,
as ``benchmark --jobs N`` runs a grid; the figure is then the mean of their env steps per second,
the per-run speed inside a grid on this machine.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import statistics
import tempfile
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

from sb3_contrib import TRPO
from stable_baselines3 import PPO
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.policies import ActorCriticPolicy
from torch.distributions import Distribution

from sb3_latent_bonus import callbacks, numpy_nn
from sb3_latent_bonus.envs.tasks import validation_tasks
from sb3_latent_bonus.experiments import algorithms
from sb3_latent_bonus.experiments.algorithms import FastPPO, FastTRPO, LeanMlpPolicy
from sb3_latent_bonus.experiments.benchmark import PRESETS
from sb3_latent_bonus.experiments.run import FAST_SETTINGS, RunSpec, run_one

DEFAULT_ENCODER = Path(__file__).resolve().parent.parent / "docs" / "results" / "paper-ppo" / "encoder.pt"

#: The per-run settings of every preset before version 0.2, written out: 8 DummyVecEnvs (SB3's
#: make_vec_env) x 256 steps; TRPO with 20 critic updates in minibatches of 128 (sb3-contrib's
#: default) at learning rate 1e-3 and target_kl 0.02; PPO with SB3's defaults (minibatch 64,
#: 10 epochs); torch's default (single-tensor) Adam.
BEFORE = {
    "trpo": {
        "n_envs": 8,
        "n_steps": 256,
        "vec_env": "dummy",
        "algo_kwargs": {
            "target_kl": 0.02,
            "n_critic_updates": 20,
            "learning_rate": 1e-3,
            "batch_size": 128,
            "fisher_subsample": 1,
            "policy_kwargs": {"optimizer_kwargs": {}},
        },
    },
    "ppo": {
        "n_envs": 8,
        "n_steps": 256,
        "vec_env": "dummy",
        "algo_kwargs": {"batch_size": 64, "n_epochs": 10, "policy_kwargs": {"optimizer_kwargs": {}}},
    },
}


def preset_spec(algo: str, steps: int, encoder: str) -> RunSpec:
    """One run of the ``paper`` preset (``paper-ppo`` for PPO) on the first validation task."""
    config = PRESETS["paper" if algo == "trpo" else "paper-ppo"]
    return replace(config.run_spec("latent", validation_tasks(1)[0], 0, encoder), total_steps=steps)


def before_spec(algo: str, steps: int, encoder: str) -> RunSpec:
    """The same run with the settings of :data:`BEFORE`."""
    return replace(preset_spec(algo, steps, encoder), **BEFORE[algo])


def fast_spec(algo: str, steps: int, encoder: str) -> RunSpec:
    """The same run with the opt-in faster settings."""
    spec = preset_spec(algo, steps, encoder)
    fast = FAST_SETTINGS[algo]
    return replace(spec, **{**fast, "algo_kwargs": {**spec.algo_kwargs, **fast["algo_kwargs"]}})


@contextlib.contextmanager
def blas_own_threads() -> Iterator[None]:
    """Runs in which NumPy's BLAS keeps its own thread count: ``run_one`` and
    ``VAERetrainCallback`` skip :func:`~sb3_latent_bonus.numpy_nn.single_blas_thread`."""
    saved = numpy_nn.single_blas_thread, callbacks.single_blas_thread
    numpy_nn.single_blas_thread = callbacks.single_blas_thread = contextlib.nullcontext
    try:
        yield
    finally:
        numpy_nn.single_blas_thread, callbacks.single_blas_thread = saved


@contextlib.contextmanager
def code_before() -> Iterator[None]:
    """Run the code of before 0.2: FastTRPO with sb3-contrib's own actor-gradient code and critic
    loop (with ``fisher_subsample=1`` the whole update is then sb3-contrib's), FastPPO with SB3's
    ``PPO.train``, SB3's ``MlpPolicy`` (``ActorCriticPolicy``; ``run_one`` uses
    ``LeanMlpPolicy`` since 0.4), SB3's ``collect_rollouts`` (``FastTRPO`` and ``FastPPO`` collect
    with the policy in NumPy since 0.4), ``torch.distributions`` validating its arguments
    (``run_one`` turns that off since 0.4), and NumPy's BLAS on its own thread count (``run_one``
    and ``VAERetrainCallback`` limit it to one thread since 0.4)."""
    saved = FastTRPO._compute_actor_grad, FastTRPO.train, FastPPO.train, Distribution.set_default_validate_args
    lean_collect = algorithms._LeanRollouts.collect_rollouts
    algorithms._LeanRollouts.collect_rollouts = OnPolicyAlgorithm.collect_rollouts  # type: ignore[assignment]
    FastTRPO._compute_actor_grad = TRPO._compute_actor_grad  # type: ignore[method-assign]
    FastTRPO.train = TRPO.train  # type: ignore[method-assign]
    FastPPO.train = PPO.train  # type: ignore[method-assign]
    Distribution.set_default_validate_args = staticmethod(lambda value: saved[3](True))  # type: ignore[method-assign]
    algorithms.LeanMlpPolicy = ActorCriticPolicy  # type: ignore[misc]  # what run_one imports
    try:
        with blas_own_threads():
            yield
    finally:
        FastTRPO._compute_actor_grad, FastTRPO.train, FastPPO.train = saved[:3]  # type: ignore[method-assign]
        Distribution.set_default_validate_args = staticmethod(saved[3])  # type: ignore[method-assign]
        algorithms.LeanMlpPolicy = LeanMlpPolicy  # type: ignore[misc]
        algorithms._LeanRollouts.collect_rollouts = lean_collect  # type: ignore[method-assign]


def steps_per_second(spec: RunSpec, before: bool = False) -> float:
    """Env steps per second of one run (its own timer: env construction to the results)."""
    with tempfile.TemporaryDirectory() as folder, code_before() if before else contextlib.nullcontext():
        result = run_one(spec, folder)
    return spec.total_steps / float(result["seconds"])


def _rate(spec: RunSpec, before: bool) -> float:
    """:func:`steps_per_second` in a worker process."""
    return steps_per_second(spec, before=before)


def measure(spec: RunSpec, before: bool, pool: ProcessPoolExecutor | None, jobs: int) -> float:
    """Env steps/s of ``spec``: one run here, or the mean of ``jobs`` copies run at once in ``pool``."""
    if pool is None:
        return steps_per_second(spec, before=before)
    return statistics.mean(pool.map(_rate, [spec] * jobs, [before] * jobs))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=163_840, help="env steps per run (default: a paper run's 163840)")
    parser.add_argument("--rounds", type=int, default=2, help="interleaved repeats (default: 2)")
    parser.add_argument("--encoder", default=str(DEFAULT_ENCODER), help="encoder file for the latent bonus")
    parser.add_argument("--json", default=None, help="also write the figures to this JSON file")
    parser.add_argument("--algos", nargs="+", choices=("trpo", "ppo"), default=["trpo", "ppo"], help="(default: both)")
    parser.add_argument("--jobs", type=int, default=1, help="copies of each run at once, as in a grid (default: 1)")
    args = parser.parse_args()
    if args.jobs < 1:
        parser.error(f"--jobs must be >= 1, got {args.jobs}")
    with contextlib.ExitStack() as stack:
        pool = stack.enter_context(ProcessPoolExecutor(args.jobs)) if args.jobs > 1 else None
        out = _measure_all(args, pool)
    print()
    where = "one run at a time" if args.jobs == 1 else f"{args.jobs} copies of each run at once, per run"
    print(f"latent bonus, {args.steps:,} steps per run, {where}, median of {args.rounds} interleaved rounds (steps/s)")
    print("| algorithm | before 0.2 | paper preset now | ratio | opt-in fast settings | ratio |")
    print("|---|---|---|---|---|---|")
    for algo, r in out.items():
        print(
            f"| {algo.upper()} | {r['before']:,.0f} | {r['preset']:,.0f} | {r['preset_ratio']:.2f}x "
            f"| {r['fast']:,.0f} | {r['fast_ratio']:.2f}x |"
        )
    if args.json:
        Path(args.json).write_text(json.dumps({**out, "jobs": args.jobs}, indent=1) + "\n")


def _measure_all(args: argparse.Namespace, pool: ProcessPoolExecutor | None) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    for algo in args.algos:  # warm-up: the first optimizer of a process imports torch._dynamo (about 1.4 s)
        warm = replace(preset_spec(algo, 2048, args.encoder), n_envs=8, n_steps=256)
        measure(warm, False, pool, args.jobs)
    for algo in args.algos:
        specs = {
            "before": before_spec(algo, args.steps, args.encoder),
            "preset": preset_spec(algo, args.steps, args.encoder),
            "fast": fast_spec(algo, args.steps, args.encoder),
        }
        seen: dict[str, list[float]] = {name: [] for name in specs}
        for r in range(args.rounds):
            for name, spec in specs.items():
                seen[name].append(measure(spec, name == "before", pool, args.jobs))
                print(f"{algo} round {r + 1} {name:7s} {seen[name][-1]:8.0f} steps/s", flush=True)
        medians = {name: statistics.median(v) for name, v in seen.items()}
        out[algo] = {
            **medians,
            "preset_ratio": medians["preset"] / medians["before"],
            "fast_ratio": medians["fast"] / medians["before"],
        }
    return out


if __name__ == "__main__":
    main()
