"""Where a run's time goes: cProfile of one ``paper``-preset run (latent bonus, first validation
task), printed as the functions with the most cumulative and own time.

    python benchmarks/profile_run.py [--algo trpo|ppo] [--steps 32768] [--top 30] [--out prof.out]

Run it on a quiet machine; cProfile's own overhead inflates many small calls, so read the
shares, not the absolute times.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import tempfile
from dataclasses import replace

from train_speed import DEFAULT_ENCODER, preset_spec, steps_per_second


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algo", choices=("trpo", "ppo"), default="trpo")
    parser.add_argument("--steps", type=int, default=32_768)
    parser.add_argument("--top", type=int, default=30)
    parser.add_argument("--encoder", default=str(DEFAULT_ENCODER))
    parser.add_argument("--out", default=None, help="also keep the raw profile (pstats file) here")
    args = parser.parse_args()
    steps_per_second(replace(preset_spec(args.algo, 2048, args.encoder)))  # warm-up (torch._dynamo import)
    spec = preset_spec(args.algo, args.steps, args.encoder)
    profile = cProfile.Profile()
    with tempfile.TemporaryDirectory():
        profile.enable()
        rate = steps_per_second(spec)
        profile.disable()
    print(f"{args.algo}: {rate:,.0f} env steps/s under the profiler ({args.steps:,} steps)")
    stats = pstats.Stats(profile)
    if args.out:
        stats.dump_stats(args.out)
    stats.sort_stats("cumulative").print_stats(args.top)
    stats.sort_stats("tottime").print_stats(args.top)


if __name__ == "__main__":
    main()
