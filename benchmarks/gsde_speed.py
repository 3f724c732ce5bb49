"""gSDE's rollouts in NumPy against SB3's ``collect_rollouts``: one run of a grid config's settings
(latent bonus, first validation task, seed 0) with ``lean_rollouts=True`` next to the same run
with ``lean_rollouts=False``, interleaved ``--rounds`` times in this one process.

    python benchmarks/gsde_speed.py [--config examples/validation/finding_gsde100_then1_262144.yaml]
        [--steps 131072] [--rounds 2] [--encoder ENC]

The figure is env steps per second (a run's own timer, from building its env to its results),
the median over the rounds, and the ratio of the two. Since 0.4 the NumPy rollouts cover gSDE
(``use_sde=True`` without squashing); before, gSDE runs took SB3's ``collect_rollouts``. The
two runs start the same way and part by float rounding (the NumPy path is torch's to about
1e-7), so their first successes, and with them the self-imitation steps they take, may differ;
each round prints both runs' first success for that reason.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

import yaml
from train_speed import DEFAULT_ENCODER

from sb3_latent_bonus.envs.tasks import validation_tasks
from sb3_latent_bonus.experiments.benchmark import config_with
from sb3_latent_bonus.experiments.run import RunSpec, run_one

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_CONFIG = ROOT / "examples" / "validation" / "finding_gsde100_then1_262144.yaml"


def spec_of(config: Path, steps: int, encoder: str, lean: bool) -> RunSpec:
    """The config's run of the latent bonus on the first validation task, seed 0."""
    overrides = yaml.safe_load(config.read_text())
    grid = config_with("paper", {k: v for k, v in overrides.items() if k not in ("n_new", "seeds", "task_set")})
    spec = grid.run_spec("latent", validation_tasks(1)[0], 0, encoder)
    return replace(spec, total_steps=steps, algo_kwargs={**spec.algo_kwargs, "lean_rollouts": lean})


def one_run(spec: RunSpec) -> dict[str, Any]:
    """Env steps/s and the first success of one run."""
    with tempfile.TemporaryDirectory() as folder:
        result = run_one(spec, folder)
    return {"rate": spec.total_steps / float(result["seconds"]), "first": result.get("steps_to_first_success")}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG, help="a grid config with use_sde")
    parser.add_argument("--steps", type=int, default=131_072, help="env steps per run (default: 131072)")
    parser.add_argument("--rounds", type=int, default=2, help="interleaved repeats (default: 2)")
    parser.add_argument("--encoder", default=str(DEFAULT_ENCODER), help="encoder file for the latent bonus")
    args = parser.parse_args()
    specs = {
        name: spec_of(args.config, args.steps, args.encoder, lean) for name, lean in (("sb3", False), ("numpy", True))
    }
    if not specs["numpy"].algo_kwargs.get("use_sde"):
        parser.error(f"--config: {args.config} does not set algo_kwargs.use_sde")
    one_run(replace(specs["numpy"], total_steps=2048))  # warm-up (the first optimizer imports torch._dynamo)
    seen: dict[str, list[float]] = {name: [] for name in specs}
    for r in range(args.rounds):
        for name, spec in specs.items():
            out = one_run(spec)
            seen[name].append(out["rate"])
            print(f"round {r + 1} {name:5s} {out['rate']:8.0f} steps/s, first success {out['first']}", flush=True)
    sb3, ours = (statistics.median(seen[n]) for n in ("sb3", "numpy"))
    print()
    print(f"{args.config.name}, {args.steps:,} steps per run, median of {args.rounds} interleaved rounds (steps/s)")
    print("| SB3's collect_rollouts | NumPy rollouts | ratio |")
    print("|---|---|---|")
    print(f"| {sb3:,.0f} | {ours:,.0f} | {ours / sb3:.2f}x |")


if __name__ == "__main__":
    main()
