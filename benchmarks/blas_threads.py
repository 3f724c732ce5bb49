"""What one BLAS thread saves a grid: two ``paper``-preset runs at once (as ``benchmark --jobs 2``
runs them on this 2-core machine), with NumPy's BLAS limited to one thread
(:func:`~sb3_latent_bonus.numpy_nn.single_blas_thread`, what every run does since 0.4) and with
BLAS's own thread count, interleaved ``--rounds`` times.

    python benchmarks/blas_threads.py [--algo trpo] [--steps 163840] [--rounds 2] [--jobs 2]

The figure is each setting's env steps per second per run (the runs' own timers), the median
over the rounds. The two settings give the same runs bit for bit (tested), so only the time
differs.
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
from concurrent.futures import ProcessPoolExecutor

from train_speed import DEFAULT_ENCODER, blas_own_threads, preset_spec, steps_per_second

from sb3_latent_bonus.experiments.run import RunSpec


def _rate(spec: RunSpec, one_thread: bool) -> float:
    """Env steps/s of one run in a worker; without ``one_thread``, BLAS keeps its thread count."""
    with contextlib.nullcontext() if one_thread else blas_own_threads():
        return steps_per_second(spec)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algo", choices=("trpo", "ppo"), default="trpo")
    parser.add_argument("--steps", type=int, default=163_840)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--jobs", type=int, default=2, help="runs at once (default: 2, as a grid here)")
    parser.add_argument("--encoder", default=str(DEFAULT_ENCODER))
    args = parser.parse_args()
    spec = preset_spec(args.algo, args.steps, args.encoder)
    seen: dict[str, list[float]] = {"one BLAS thread": [], "BLAS's own threads": []}
    with ProcessPoolExecutor(args.jobs) as pool:
        warm = preset_spec(args.algo, 2048, args.encoder)
        list(pool.map(_rate, [warm] * args.jobs, [True] * args.jobs))
        for r in range(args.rounds):
            for name in seen:
                one = name == "one BLAS thread"
                rates = list(pool.map(_rate, [spec] * args.jobs, [one] * args.jobs))
                seen[name].append(statistics.mean(rates))
                print(f"round {r + 1} {name:20s} {seen[name][-1]:8.0f} steps/s per run", flush=True)
    one, own = (statistics.median(v) for v in seen.values())
    print(f"\n{args.algo}, {args.jobs} runs at once, {args.steps:,} steps each, median of {args.rounds} rounds:")
    print(f"one BLAS thread {one:,.0f} steps/s per run, BLAS's own threads {own:,.0f}: {one / own:.2f}x")


if __name__ == "__main__":
    main()
