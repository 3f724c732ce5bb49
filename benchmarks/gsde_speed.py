"""gSDE's speed-ups against the code before them: one run of a grid config's settings (latent
bonus, first validation task, seed 0) as the experiments run it now next to the same run with
SB3's ``collect_rollouts`` (``lean_rollouts=False``) and self-imitation's steps through
autograd (``LeanMlpPolicy.imitation_grad_`` declining), interleaved ``--rounds`` times in this
one process.

    python benchmarks/gsde_speed.py [--config examples/validation/finding_gsde100_then1_262144.yaml]
        [--steps 131072] [--rounds 2] [--encoder ENC]

The figure is env steps per second (a run's own timer, from building its env to its results),
the median over the rounds, and the ratio of the two. Since 0.4 the NumPy rollouts cover gSDE
(``use_sde=True`` without squashing) and self-imitation's gradient is written by hand for it
(``_SDEActorGrad``); before, gSDE runs took SB3's ``collect_rollouts`` and autograd. The two
runs start the same way and part by float rounding (the NumPy path is torch's to about 1e-7),
so their first successes, and with them the self-imitation steps they take, may differ; each
round prints both runs' first success for that reason.
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import tempfile
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import yaml
from train_speed import DEFAULT_ENCODER

from sb3_latent_bonus.envs.tasks import validation_tasks
from sb3_latent_bonus.experiments.algorithms import LeanMlpPolicy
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


@contextlib.contextmanager
def imitation_by_autograd() -> Iterator[None]:
    """Self-imitation's steps through autograd: ``LeanMlpPolicy``'s hand-written hook declines."""
    saved = LeanMlpPolicy.imitation_grad_
    LeanMlpPolicy.imitation_grad_ = lambda *args, **kwargs: None  # type: ignore[method-assign]
    try:
        yield
    finally:
        LeanMlpPolicy.imitation_grad_ = saved  # type: ignore[method-assign]


def one_run(spec: RunSpec, before: bool = False) -> dict[str, Any]:
    """Env steps/s and the first success of one run (``before``: self-imitation by autograd)."""
    with tempfile.TemporaryDirectory() as folder, imitation_by_autograd() if before else contextlib.nullcontext():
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
        name: spec_of(args.config, args.steps, args.encoder, lean) for name, lean in (("before", False), ("now", True))
    }
    if not specs["now"].algo_kwargs.get("use_sde"):
        parser.error(f"--config: {args.config} does not set algo_kwargs.use_sde")
    one_run(replace(specs["now"], total_steps=2048))  # warm-up (the first optimizer imports torch._dynamo)
    seen: dict[str, list[float]] = {name: [] for name in specs}
    for r in range(args.rounds):
        for name, spec in specs.items():
            out = one_run(spec, before=name == "before")
            seen[name].append(out["rate"])
            print(f"round {r + 1} {name:6s} {out['rate']:8.0f} steps/s, first success {out['first']}", flush=True)
    before, now = (statistics.median(seen[n]) for n in ("before", "now"))
    print()
    print(f"{args.config.name}, {args.steps:,} steps per run, median of {args.rounds} interleaved rounds (steps/s)")
    print("| before (SB3's collect_rollouts, autograd self-imitation) | now | ratio |")
    print("|---|---|---|")
    print(f"| {before:,.0f} | {now:,.0f} | {now / before:.2f}x |")


if __name__ == "__main__":
    main()
