"""The paper's comparison as one resumable command: prior tasks -> encoder -> every method on
held-out new tasks x seeds -> aggregate table, JSON and figures.

Presets (``PRESETS``): ``quick`` (minutes; the demo and CI use it), ``paper`` (TRPO, 10 new
tasks, 5 seeds, all seven methods) and ``paper-ppo`` (the same grid with PPO). Runs execute in
parallel processes or as Ray tasks (:mod:`sb3_latent_bonus.backends`); a run whose folder
holds results is never redone, so a long preset can be completed over several sittings.
"""

from __future__ import annotations

import inspect
import json
import time
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from sb3_latent_bonus.backends import BACKENDS, import_ray, run_jobs
from sb3_latent_bonus.encoder import MultiHeadRewardNet, train_encoder
from sb3_latent_bonus.experiments.aggregate import probability_of_improvement, stratified_bootstrap_ci
from sb3_latent_bonus.experiments.methods import METHODS as METHOD_TABLE
from sb3_latent_bonus.experiments.run import METHODS, RESULTS_FILE, RunSpec, run_one
from sb3_latent_bonus.serialization import atomic_write_text

TASK_SETS = ("new", "validation")
#: the methods with a state bonus (those ``bonus_kwargs`` reach).
BONUS_METHODS = tuple(name for name, m in METHOD_TABLE.items() if m.state_bonus)
#: the arguments of :func:`~sb3_latent_bonus.encoder.train_encoder` a grid's ``encoder_kwargs``
#: may set: all but the data, its inputs (the prior tasks' entries but the goal), ``progress``
#: and ``epochs`` (which is ``encoder_epochs``).
_ENCODER_PARAMETERS = inspect.signature(train_encoder).parameters
ENCODER_KWARGS = tuple(p for p in _ENCODER_PARAMETERS if p not in {"dataset", "input_indices", "progress", "epochs"})


def task_ids(task_set: str, n: int) -> tuple[int, ...]:
    """The first ``n`` ids of the reported new tasks or of the validation tasks."""
    from sb3_latent_bonus.envs.tasks import task_split, validation_tasks

    if task_set not in TASK_SETS:
        raise ValueError(f"task_set must be one of {TASK_SETS}, got {task_set!r}")
    return task_split(0, n).new if task_set == "new" else validation_tasks(n)


@dataclass
class BenchmarkConfig:
    """A benchmark grid.

    :param algo: ``"trpo"`` or ``"ppo"``.
    :param methods: methods to compare (``latent`` is ours).
    :param n_prior: prior tasks for the encoder.
    :param prior_steps: logged steps per prior task (scripted collection).
    :param encoder_epochs: encoder training epochs.
    :param n_new: held-out new tasks.
    :param seeds: seeds per task and method.
    :param total_steps: training steps per run.
    :param beta: bonus weight or schedule (the same for every state-bonus method).
    :param success_threshold: bonus switch-off threshold (the same for every method).
    :param entropy_beta: weight of the ``action_entropy`` method's bonus.
    :param entropy_bounded: the ``action_entropy`` method's bonus of the action squashed into
        the action box (:class:`~sb3_latent_bonus.callbacks.ActionEntropyBonusCallback`'s
        ``bounded``); ``False`` (default): the paper's ``-log pi(a|s)``.
    :param n_envs: envs per run.
    :param n_steps: rollout length per env.
    :param vec_env: ``"pusher"`` (:class:`~sb3_latent_bonus.envs.vector.PusherVecEnv`) or
        ``"dummy"`` (SB3's ``make_vec_env``); the same steps either way.
    :param algo_kwargs: more arguments of the algorithm, over
        :data:`~sb3_latent_bonus.experiments.run.ALGO_DEFAULTS`.
    :param bonus_kwargs: more arguments of the state bonus (the same for every state-bonus
        method): of :class:`~sb3_latent_bonus.wrappers.VecLatentEntropyBonus` and
        :class:`~sb3_latent_bonus.bonus.BonusModel`, e.g. ``{"normalize": "refit"}``.
    :param task_set: ``"new"`` (the reported new tasks) or ``"validation"`` (validation tasks,
        ids from 2,000,000: for tuning settings without looking at the reported tasks).
    :param env_kwargs: more arguments of the env (e.g. ``{"reward_type": "binary"}``), the same
        for the prior tasks' collection and for every run.
    :param self_imitation: arguments of the
        :class:`~sb3_latent_bonus.callbacks.SelfImitationCallback` every run adds (every method
        alike), or ``None`` (default) for none.
    :param rollout_schedule: arguments of the
        :class:`~sb3_latent_bonus.callbacks.RolloutLengthOnSuccess` every run adds (every
        method alike), e.g. ``{"n_steps": 128}``, or ``None`` (default) for none.
    :param action_std_cap: arguments of the :class:`~sb3_latent_bonus.callbacks.MaxActionStd`
        every run adds (every method alike), e.g. ``{"max_std": 1.0, "n_successes": 1}``, or
        ``None`` (default) for none.
    :param success_settings: arguments of the
        :class:`~sb3_latent_bonus.callbacks.SettingsOnSuccess` every run adds (every method
        alike), e.g. ``{"settings": {"target_kl": 0.05}}``, or ``None`` (default) for none.
    :param gaussian_on_success: arguments of the
        :class:`~sb3_latent_bonus.callbacks.GaussianOnSuccess` every run adds (every method
        alike; the runs need ``algo_kwargs`` with ``use_sde: true``), ``{}`` for its defaults,
        or ``None`` (default) for none.
    :param encoder_kwargs: more arguments of :func:`~sb3_latent_bonus.encoder.train_encoder`
        for the latent method's encoder (e.g. ``{"latent_dim": 2}``), trained on the grid's
        prior tasks; ``encoder_epochs`` sets its epochs. An ``encoder.pt`` already in the
        output folder is used only if its sizes match these.
    """

    algo: str = "trpo"
    methods: list[str] = field(default_factory=lambda: ["latent", "oracle", "full"])
    n_prior: int = 10
    prior_steps: int = 20_000
    encoder_epochs: int = 20
    n_new: int = 3
    seeds: int = 2
    total_steps: int = 61_440
    beta: float | dict[str, Any] = 0.1
    success_threshold: float | None = None
    entropy_beta: float = 0.01
    entropy_bounded: bool = False
    n_envs: int = 8
    n_steps: int = 256
    vec_env: str = "pusher"
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    task_set: str = "new"
    bonus_kwargs: dict[str, Any] = field(default_factory=dict)
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    self_imitation: dict[str, Any] | None = None
    rollout_schedule: dict[str, Any] | None = None
    action_std_cap: dict[str, Any] | None = None
    success_settings: dict[str, Any] | None = None
    gaussian_on_success: dict[str, Any] | None = None
    encoder_kwargs: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.task_set not in TASK_SETS:
            raise ValueError(f"task_set must be one of {TASK_SETS}, got {self.task_set!r}")
        unknown = [m for m in self.methods if m not in METHODS]
        if unknown:
            raise ValueError(f"methods must be among {METHODS}, got {unknown}")
        beta = self.entropy_beta
        if isinstance(beta, bool) or not isinstance(beta, (int, float)) or beta < 0:
            raise ValueError(f"entropy_beta must be a number >= 0, got {self.entropy_beta!r}")
        if not isinstance(self.entropy_bounded, bool):
            raise ValueError(f"entropy_bounded must be true or false, got {self.entropy_bounded!r}")
        if "task_id" in self.env_kwargs:
            raise ValueError("env_kwargs must not set task_id: the grid sets each run's task")
        unknown = sorted(set(self.encoder_kwargs) - set(ENCODER_KWARGS))
        if unknown:
            raise ValueError(
                f"encoder_kwargs has unknown keys {unknown}; known: {list(ENCODER_KWARGS)} "
                "(the epochs are encoder_epochs)"
            )
        for name in ("n_prior", "n_new", "seeds", "total_steps", "prior_steps", "encoder_epochs"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")

    def run_spec(self, method: str, task_id: int, seed: int, encoder: str | None = None) -> RunSpec:
        """The run of this grid for ``method`` on ``task_id`` with ``seed`` (what ``train
        --preset`` runs by hand)."""
        return RunSpec(
            method=method,
            algo=self.algo,
            task_id=task_id,
            seed=seed,
            total_steps=self.total_steps,
            n_envs=self.n_envs,
            n_steps=self.n_steps,
            vec_env=self.vec_env,
            beta=self.beta,
            success_threshold=self.success_threshold,
            encoder=encoder if method == "latent" else None,
            entropy_beta=self.entropy_beta if method == "action_entropy" else RunSpec.entropy_beta,
            entropy_bounded=self.entropy_bounded and method == "action_entropy",
            algo_kwargs=dict(self.algo_kwargs),
            bonus_kwargs=dict(self.bonus_kwargs) if method in BONUS_METHODS else {},
            env_kwargs=dict(self.env_kwargs),
            self_imitation=None if self.self_imitation is None else dict(self.self_imitation),
            rollout_schedule=None if self.rollout_schedule is None else dict(self.rollout_schedule),
            action_std_cap=None if self.action_std_cap is None else dict(self.action_std_cap),
            success_settings=None if self.success_settings is None else dict(self.success_settings),
            gaussian_on_success=None if self.gaussian_on_success is None else dict(self.gaussian_on_success),
        )

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> BenchmarkConfig:
        known = set(cls.__dataclass_fields__)
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown benchmark settings {sorted(unknown)}; known: {sorted(known)}")
        return cls(**d)


_PAPER = BenchmarkConfig(
    algo="trpo",
    methods=list(METHODS),
    prior_steps=100_000,
    encoder_epochs=60,
    n_new=10,
    seeds=5,
    total_steps=163_840,  # 80 rollouts of 8 x 256 (see the experiments page for the wall time)
    success_threshold=0.1,  # bonus off once 10% of episodes succeed, as in the runs that solved tasks
)
PRESETS: dict[str, BenchmarkConfig] = {
    "quick": BenchmarkConfig(),
    "paper": _PAPER,
    "paper-ppo": replace(_PAPER, algo="ppo"),
}


def _run(spec: RunSpec, folder: str, tensorboard: bool | None = None) -> dict[str, Any]:
    return run_one(spec, folder, tensorboard=tensorboard)


def run_specs(config: BenchmarkConfig, encoder: str | None) -> list[RunSpec]:
    """Every run of the grid, in a fixed order."""

    return [
        config.run_spec(method, task_id, seed, encoder)
        for task_id in task_ids(config.task_set, config.n_new)
        for seed in range(config.seeds)
        for method in config.methods
    ]


def _check_encoder_sizes(path: Path, encoder_kwargs: dict[str, Any]) -> None:
    """Refuse an ``encoder.pt`` whose sizes are not those ``encoder_kwargs`` asks for (e.g. one
    copied in from another grid), rather than run the latent method on the wrong encoder."""
    stored = MultiHeadRewardNet.load(path).config
    for key in ("latent_dim", "hidden", "head_hidden"):
        wanted = encoder_kwargs.get(key, _ENCODER_PARAMETERS[key].default)
        if key == "hidden":
            wanted = [int(h) for h in wanted]
        if stored[key] != wanted:
            raise ValueError(
                f"{path} has {key}={stored[key]!r} but the grid's encoder_kwargs ask for {key}={wanted!r}: "
                "remove the file to train the encoder again, or set encoder_kwargs to match it"
            )


def run_benchmark(
    config: BenchmarkConfig,
    out_dir: str | Path,
    n_jobs: int | None = None,
    progress: Callable[[str], None] = print,
    backend: str = "process",
    address: str | None = None,
    tensorboard: bool | None = None,
) -> dict[str, Any]:
    """Run (or resume) the grid in ``out_dir`` and write ``results.json``, ``table.md`` and the
    figures. Returns the aggregate.

    :param n_jobs: most runs at once (default: every CPU).
    :param backend: where the runs execute: ``"process"`` (local processes) or ``"ray"`` (a
        local Ray instance, or the cluster at ``address``); see :mod:`sb3_latent_bonus.backends`.
    :param address: the Ray cluster's address (``backend="ray"`` only).
    :param tensorboard: each run also writes TensorBoard event files (``runs/RUN/tb``); ``None``
        (default): when the ``tensorboard`` package is installed.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if backend == "ray":
        import_ray()  # fail before any long work when Ray is missing
    from sb3_latent_bonus.envs.collect import collect_prior_tasks
    from sb3_latent_bonus.envs.tasks import task_split
    from sb3_latent_bonus.experiments.pipeline import train_encoder_files

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if (out / "config.json").is_file() and load_config(out) != config:
        raise ValueError(f"{out} holds a benchmark with other settings (its config.json); use another --out")
    atomic_write_text(out / "config.json", json.dumps(asdict(config), indent=1) + "\n")
    t0 = time.perf_counter()
    encoder: str | None = None
    if "latent" in config.methods:
        encoder_path = out / "encoder.pt"
        if encoder_path.exists():
            _check_encoder_sizes(encoder_path, config.encoder_kwargs)
        else:
            progress(f"[prior] collecting {config.n_prior} prior tasks x {config.prior_steps} steps")
            collect_prior_tasks(
                out / "prior",
                task_split(config.n_prior, 0).prior,
                config.prior_steps,
                n_jobs=n_jobs,
                env_kwargs=dict(config.env_kwargs) or None,
            )
            progress("[encoder] training")
            trained = train_encoder_files(
                out / "prior",
                encoder_path,
                inputs="no-goal",
                epochs=config.encoder_epochs,
                progress=False,
                **config.encoder_kwargs,
            )
            trained.loss_figure.replace(out / "encoder_loss.png")
        encoder = str(encoder_path)
    specs = run_specs(config, encoder)
    todo = [s for s in specs if not (out / "runs" / s.run_id / RESULTS_FILE).exists()]
    progress(f"[runs] {len(specs)} runs, {len(specs) - len(todo)} already done, {len(todo)} to go")
    finished = already = len(specs) - len(todo)
    t_runs = time.perf_counter()

    def done(r: dict[str, Any]) -> None:
        nonlocal finished
        finished += 1
        success, seconds = r["final_success"], r["seconds"]
        left = len(specs) - finished
        eta = ""
        if left:  # this sitting's wall time per finished run, parallel runs included
            eta = f"; {_duration_text(left * (time.perf_counter() - t_runs) / (finished - already))} left"
        progress(f"[runs] {finished}/{len(specs)} {r['run_id']}: final success {success:.2f} ({seconds:.0f} s{eta})")

    jobs = [(s, str((out / "runs" / s.run_id).resolve()), tensorboard) for s in todo]
    run_jobs(_run, jobs, backend=backend, n_jobs=n_jobs, address=address, on_result=done)
    summary = report_benchmark(config, out, encoder)
    summary["wall_seconds_this_sitting"] = time.perf_counter() - t0
    atomic_write_text(out / "results.json", json.dumps(summary, indent=1) + "\n")
    return summary


def _duration_text(seconds: float) -> str:
    """``"about 2 h 05 min"``, ``"about 7 min"`` or ``"about 40 s"``."""
    if seconds < 60:
        return f"about {seconds:.0f} s"
    minutes = round(seconds / 60)
    return f"about {minutes // 60} h {minutes % 60:02d} min" if minutes >= 60 else f"about {minutes} min"


def load_config(out_dir: str | Path) -> BenchmarkConfig:
    """The grid a benchmark folder was run with (its ``config.json``)."""
    path = Path(out_dir) / "config.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: is {out_dir} a benchmark folder (--out)?")
    return BenchmarkConfig.from_dict(json.loads(path.read_text()))


def report_benchmark(config: BenchmarkConfig, out_dir: str | Path, encoder: str | None = None) -> dict[str, Any]:
    """Aggregate the finished runs of ``out_dir`` and write ``results.json``, ``table.md`` and
    ``success_curves.png``; runs nothing.

    While a grid is incomplete only the tasks whose every seed and method has finished are
    aggregated (so every method is compared on the same tasks); ``tasks_done`` and
    ``runs_done`` say how much of the grid that is.
    """
    out = Path(out_dir)
    if encoder is None and "latent" in config.methods:
        encoder = str(out / "encoder.pt")
    specs = run_specs(config, encoder)
    done = {s.run_id: out / "runs" / s.run_id / RESULTS_FILE for s in specs}
    finished = {k for k, v in done.items() if v.exists()}
    complete_tasks = [
        t for t in dict.fromkeys(s.task_id for s in specs) if all(s.run_id in finished for s in specs if s.task_id == t)
    ]
    if not complete_tasks:
        raise ValueError(
            f"no new task of {out} has all its {config.seeds} seeds x {len(config.methods)} methods finished yet "
            f"({len(finished)} of {len(specs)} runs done)"
        )
    results = [json.loads(done[s.run_id].read_text()) for s in specs if s.task_id in complete_tasks]
    shown = replace(config, n_new=len(complete_tasks))
    summary = aggregate(results, shown)
    summary["config"] = asdict(config)
    summary["tasks_done"] = len(complete_tasks)
    summary["runs_done"] = len(finished)
    summary["runs_total"] = len(specs)
    summary["run_seconds_total"] = float(sum(r["seconds"] for r in results))
    atomic_write_text(out / "results.json", json.dumps(summary, indent=1) + "\n")
    atomic_write_text(out / "table.md", markdown_table(summary) + "\n")
    plot_curves(results, shown, out / "success_curves.png")
    return summary


def _scores(results: list[dict[str, Any]], method: str, key: str, config: BenchmarkConfig) -> np.ndarray:
    """``(seeds, tasks)`` table of ``key`` for ``method``."""
    tasks = sorted({r["spec"]["task_id"] for r in results})
    table = np.full((config.seeds, len(tasks)), np.nan)
    for r in results:
        if r["spec"]["method"] == method:
            value = r[key]
            if key == "steps_to_first_success":
                value = config.total_steps if value is None else value  # never: the whole budget
            table[r["spec"]["seed"], tasks.index(r["spec"]["task_id"])] = value
    return table


def aggregate(results: list[dict[str, Any]], config: BenchmarkConfig) -> dict[str, Any]:
    """IQM (and the mean of final success) with stratified-bootstrap 95% CIs per method, the
    fraction of runs that solved their task (final success >= 0.8, with its CI) and that ever
    succeeded, and P(ours > baseline)."""
    methods: dict[str, Any] = {}
    for m in config.methods:
        entry: dict[str, Any] = {}
        for key in ("final_success", "final_return", "steps_to_first_success"):
            point, low, high = stratified_bootstrap_ci(_scores(results, m, key, config), n_resamples=2000)
            entry[key] = {"iqm": point, "ci95": [low, high]}
        success = _scores(results, m, "final_success", config)
        point, low, high = stratified_bootstrap_ci(success, statistic=np.mean, n_resamples=2000)
        entry["final_success_mean"] = {"mean": point, "ci95": [low, high]}
        solved = (success >= 0.8).astype(np.float64)
        point, low, high = stratified_bootstrap_ci(solved, statistic=np.mean, n_resamples=2000)
        entry["solved_fraction"] = point
        entry["solved_fraction_ci95"] = [low, high]
        ever = [r["steps_to_first_success"] is not None for r in results if r["spec"]["method"] == m]
        entry["ever_succeeded_fraction"] = float(np.mean(ever))
        methods[m] = entry
    poi = {}
    if "latent" in config.methods:
        ours = _scores(results, "latent", "final_success", config)
        for m in config.methods:
            if m != "latent":
                poi[m] = probability_of_improvement(ours, _scores(results, m, "final_success", config))
    return {
        "config": asdict(config),
        "methods": methods,
        "probability_of_improvement_latent_over": poi,
        "latent_iqm_ratio_over": _ratios(methods),
        "per_task_mean_final_success": _per_task(results, config),
        "runs": [
            {k: r[k] for k in ("run_id", "final_success", "final_return", "steps_to_first_success", "seconds")}
            for r in results
        ],
    }


def _solved_text(entry: dict[str, Any]) -> str:
    """``"20% [10%, 30%]"``: the solved fraction with its interval (results before 0.3 have none)."""
    ci = entry.get("solved_fraction_ci95")
    text = f"{entry['solved_fraction']:.0%}"
    return f"{text} [{ci[0]:.0%}, {ci[1]:.0%}]" if ci else text


def _per_task(results: list[dict[str, Any]], config: BenchmarkConfig) -> dict[str, dict[str, float]]:
    """Mean final success over seeds, per new task and method."""
    tasks = sorted({r["spec"]["task_id"] for r in results})
    return {
        str(t): {
            m: float(
                np.mean([r["final_success"] for r in results if r["spec"]["task_id"] == t and r["spec"]["method"] == m])
            )
            for m in config.methods
        }
        for t in tasks
    }


def _ratios(methods: dict[str, Any]) -> dict[str, float | None]:
    """IQM final success of latent divided by each other method's (None when that one is 0)."""
    if "latent" not in methods:
        return {}
    ours = methods["latent"]["final_success"]["iqm"]
    ratios: dict[str, float | None] = {}
    for m, e in methods.items():
        if m != "latent":
            theirs = e["final_success"]["iqm"]
            ratios[m] = float(ours / theirs) if theirs > 0 else None
    return ratios


def _ratio_text(method: str, summary: dict[str, Any]) -> str:
    ratios = summary.get("latent_iqm_ratio_over", {})
    if method not in ratios:
        return ""
    if ratios[method] is not None:
        return f"{ratios[method]:.2f}"
    return "both 0" if summary["methods"]["latent"]["final_success"]["iqm"] == 0 else "inf (method 0)"


def _grid_text(tasks: int, seeds: int, task_set: str = "new") -> str:
    """``"10 new tasks x 5 seeds"``, singular where a count is 1."""
    return f"{tasks} {task_set} task{'s' * (tasks != 1)} x {seeds} seed{'s' * (seeds != 1)}"


def _after_successes(n: int) -> str:
    """``""`` (0), ``" after the first success"`` (1) or ``" after N successes"``."""
    return "" if n == 0 else " after the first success" if n == 1 else f" after {n} successes"


def markdown_table(summary: dict[str, Any]) -> str:
    """The aggregate as a markdown table."""
    c = summary["config"]
    tasks = summary.get("tasks_done", c["n_new"])
    partial = f" (partial: {tasks} of {c['n_new']} tasks complete)" if tasks < c["n_new"] else ""
    vec = f"{c.get('n_envs', 8)} envs x {c.get('n_steps', 256)} steps"
    if c.get("rollout_schedule") is not None:
        from sb3_latent_bonus.callbacks import RolloutLengthOnSuccess

        schedule = RolloutLengthOnSuccess(**c["rollout_schedule"])
        vec += f", {schedule.n_steps} steps{_after_successes(schedule.n_successes)}"
    if c.get("self_imitation") is not None:
        from sb3_latent_bonus.callbacks import SelfImitationCallback

        sil = SelfImitationCallback(**c["self_imitation"])
        best = "" if sil.keep_best is None else f" of the {sil.keep_best} best episodes"
        vec += f", self-imitation of {sil.n_updates} steps per update{best}"
    if c.get("action_std_cap") is not None:
        from sb3_latent_bonus.callbacks import MaxActionStd

        cap = MaxActionStd(**c["action_std_cap"])
        vec += f", action std at most {cap.max_std:g}{_after_successes(cap.n_successes)}"
    if c.get("success_settings") is not None:
        from sb3_latent_bonus.callbacks import SettingsOnSuccess

        change = SettingsOnSuccess(**c["success_settings"])
        values = ", ".join(f"{k} {v:g}" for k, v in change.settings.items())
        vec += f", {values}{_after_successes(change.n_successes)}"
    if c.get("gaussian_on_success") is not None:
        from sb3_latent_bonus.callbacks import GaussianOnSuccess

        gaussian = GaussianOnSuccess(**c["gaussian_on_success"])
        vec += f", gSDE's noise replaced by a Gaussian{_after_successes(gaussian.n_successes)}"
    if c.get("entropy_beta", BenchmarkConfig.entropy_beta) != BenchmarkConfig.entropy_beta:
        vec += f", action-entropy beta {c['entropy_beta']:g}"
    if c.get("entropy_bounded"):
        vec += ", the action-entropy bonus of the action squashed into the box"
    for name in ("algo_kwargs", "bonus_kwargs", "env_kwargs", "encoder_kwargs"):
        if c.get(name):
            vec += f", {name} {json.dumps(c[name], sort_keys=True)}"
    lines = [
        f"{c['algo'].upper()}, {_grid_text(tasks, c['seeds'], c.get('task_set', 'new'))}, "
        f"{c['total_steps']:,} steps per run ({vec}){partial}; "
        "IQM [95% stratified-bootstrap CI]",
        "",
        "| method | final success | mean final success | final return | steps to first success "
        "| ever succeeded | solved (>= 0.8) | P(latent > method) | latent IQM / method IQM |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for m, e in summary["methods"].items():
        fs, fr, st = e["final_success"], e["final_return"], e["steps_to_first_success"]
        mean, poi = e["final_success_mean"], summary["probability_of_improvement_latent_over"].get(m)
        cells = [
            m,
            f"{fs['iqm']:.3f} [{fs['ci95'][0]:.3f}, {fs['ci95'][1]:.3f}]",
            f"{mean['mean']:.3f} [{mean['ci95'][0]:.3f}, {mean['ci95'][1]:.3f}]",
            f"{fr['iqm']:.2f} [{fr['ci95'][0]:.2f}, {fr['ci95'][1]:.2f}]",
            f"{st['iqm']:.0f} [{st['ci95'][0]:.0f}, {st['ci95'][1]:.0f}]",
            f"{e['ever_succeeded_fraction']:.0%}",
            _solved_text(e),
            "" if poi is None else f"{poi:.2f}",
            _ratio_text(m, summary),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    per_task = summary.get("per_task_mean_final_success", {})
    if per_task:
        methods = list(summary["methods"])
        lines += ["", "Mean final success over seeds, per new task:", ""]
        lines += ["| task | " + " | ".join(methods) + " |", "|---" * (len(methods) + 1) + "|"]
        for task, row in per_task.items():
            lines.append(f"| {task} | " + " | ".join(f"{row[m]:.3f}" for m in methods) + " |")
    return "\n".join(lines)


def plot_curves(results: list[dict[str, Any]], config: BenchmarkConfig, path: str | Path) -> Path:
    """Success-rate and return curves per method: mean over runs with a bootstrap 95% band."""
    from matplotlib.ticker import FuncFormatter

    from sb3_latent_bonus.plotting import pyplot, save_figure

    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), dpi=120)
    rng = np.random.default_rng(0)
    for m in config.methods:
        runs = [r for r in results if r["spec"]["method"] == m]
        if not runs:
            continue
        steps = np.array(runs[0]["curve"]["steps"])
        for ax, key in zip(axes, ("success", "return")):
            y = np.array([[np.nan if v is None else v for v in r["curve"][key]] for r in runs], dtype=float)
            with warnings.catch_warnings():  # bins where no episode ended are NaN, and stay gaps
                warnings.simplefilter("ignore", RuntimeWarning)
                mean = np.nanmean(y, axis=0)
                boots = np.array([np.nanmean(y[rng.integers(0, len(y), len(y))], axis=0) for _ in range(500)])
                low, high = np.nanpercentile(boots, [2.5, 97.5], axis=0)
            (line,) = ax.plot(steps, mean, label=m)
            ax.fill_between(steps, low, high, color=line.get_color(), alpha=0.2)
    axes[0].set_ylabel("success rate (episodes with reward)")
    axes[1].set_ylabel("task return per episode")
    for ax in axes:
        ax.set_xlabel("env steps")
        ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"{x / 1000:g}k"))
        ax.legend(fontsize=8)
    grid = _grid_text(config.n_new, config.seeds, config.task_set)
    fig.suptitle(f"{config.algo.upper()}: {grid} (mean, 95% bootstrap band)")
    return save_figure(fig, path)


def config_with(preset: str, overrides: dict[str, Any]) -> BenchmarkConfig:
    """A preset with some settings replaced (from flags or a config file)."""
    if preset not in PRESETS:
        raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {preset!r}")
    base = PRESETS[preset]
    known = set(BenchmarkConfig.__dataclass_fields__)
    unknown = set(overrides) - known
    if unknown:
        raise ValueError(f"unknown benchmark settings {sorted(unknown)}; known: {sorted(known)}")
    return replace(base, **overrides)
