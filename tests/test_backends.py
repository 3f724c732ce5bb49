"""run_jobs: every backend gives the same results in job order, reports each as it finishes, and
lets a job's exception through; Ray's tests skip where Ray is not installed."""

from __future__ import annotations

import logging
import re
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

from sb3_latent_bonus.backends import BACKENDS, RAY_INSTALL, run_jobs
from sb3_latent_bonus.experiments.run import RunSpec, run_one


def draw(seed: int, n: int) -> dict[str, Any]:
    """A pure job: ``n`` normal draws seeded by ``seed``."""
    x = np.random.default_rng(seed).normal(size=n)
    return {"seed": seed, "n": n, "sum": float(x.sum()), "max": float(x.max())}


def fail_on(seed: int, bad: int) -> int:
    if seed == bad:
        raise ValueError(f"seed {seed} is bad")
    return seed


JOBS = [(seed, 3 + seed % 4) for seed in range(6)]
EXPECTED = [draw(seed, n) for seed, n in JOBS]


def draw_last(seed: int, n: int, marker_dir: str) -> dict[str, Any]:
    """``draw``; job 0 waits until every other job has written its marker (up to 60 s), then
    0.5 s more, so that it finishes last however long the backend's workers take to start."""
    if seed == 0:
        others = [Path(marker_dir, str(s)) for s, _ in JOBS if s != 0]
        deadline = time.monotonic() + 60.0
        while not all(m.exists() for m in others) and time.monotonic() < deadline:
            time.sleep(0.02)
        time.sleep(0.5)
    result = draw(seed, n)
    Path(marker_dir, str(seed)).touch()
    return result


def check_results(backend: str, n_jobs: int, **kwargs: Any) -> None:
    """Results in job order, each reported once; with several workers in finish order (job 0,
    which waits for the others, last)."""
    seen: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as marker_dir:
        if n_jobs > 1:
            results = run_jobs(
                draw_last,
                [(*job, marker_dir) for job in JOBS],
                backend=backend,
                n_jobs=n_jobs,
                on_result=seen.append,
                **kwargs,
            )
        else:
            results = run_jobs(draw, JOBS, backend=backend, n_jobs=n_jobs, on_result=seen.append, **kwargs)
    assert results == EXPECTED
    assert sorted(seen, key=lambda r: r["seed"]) == EXPECTED  # once per job
    if n_jobs > 1:
        assert seen[-1]["seed"] == 0


def check_error(backend: str, n_jobs: int) -> None:
    with pytest.raises(ValueError, match="seed 3 is bad") as info:
        run_jobs(fail_on, [(seed, 3) for seed in range(5)], backend=backend, n_jobs=n_jobs)
    if sys.version_info >= (3, 11):
        assert "in job 3 of 5: fail_on(*(3, 3))" in info.value.__notes__


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"backend": "dask"}, "backend must be one of \\('process', 'ray'\\), got 'dask'"),
        ({"n_jobs": 0}, "n_jobs must be >= 1"),
        ({"address": "head:6379"}, 'address is only used by backend="ray"'),
    ],
)
def test_bad_arguments_are_refused(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        run_jobs(draw, JOBS, **kwargs)


def test_no_jobs_start_nothing() -> None:
    assert run_jobs(draw, [], backend="ray") == []


@pytest.mark.parametrize("n_jobs", [1, 2])
def test_process_results_in_job_order(n_jobs: int) -> None:
    check_results("process", n_jobs)


@pytest.mark.parametrize("n_jobs", [1, 2])
def test_process_job_error_surfaces(n_jobs: int) -> None:
    check_error("process", n_jobs)


def test_missing_ray_says_how_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` now fails, as where it is absent
    with pytest.raises(ImportError, match=re.escape(RAY_INSTALL)):
        run_jobs(draw, JOBS, backend="ray")


def test_real_runs_match_across_backends(tmp_path: Path) -> None:
    """Two real training runs give identical results in a process pool and in Ray tasks (on a
    local instance that run_jobs starts and shuts down itself)."""
    ray = pytest.importorskip("ray")
    was_running = ray.is_initialized()
    specs = [
        RunSpec(method="oracle", algo="ppo", total_steps=512, n_envs=2, n_steps=128, task_id=2_000_000, seed=seed)
        for seed in (0, 1)
    ]
    results = {
        backend: run_jobs(run_one, [(s, str(tmp_path / backend / s.run_id)) for s in specs], backend=backend, n_jobs=2)
        for backend in BACKENDS
    }
    assert ray.is_initialized() == was_running
    keys = ("run_id", "curve", "final_success", "final_return", "steps_to_first_success", "n_episodes")
    process, on_ray = ([{k: r[k] for k in keys} for r in results[b]] for b in BACKENDS)
    assert [r["run_id"] for r in process] == [s.run_id for s in specs]
    assert process == on_ray
    for backend in BACKENDS:
        assert all((tmp_path / backend / s.run_id / "results.json").is_file() for s in specs)


@pytest.fixture(scope="module")
def ray_instance() -> Iterator[ModuleType]:
    """One local Ray instance for the tests below (run_jobs uses it as it is)."""
    ray = pytest.importorskip("ray")
    module = sys.modules[__name__]
    ray.cloudpickle.register_pickle_by_value(module)  # the workers cannot import this test file
    ray.init(address="local", num_cpus=2, include_dashboard=False, logging_level=logging.WARNING)
    yield ray
    ray.shutdown()
    ray.cloudpickle.unregister_pickle_by_value(module)


def test_ray_results_in_job_order(ray_instance: ModuleType) -> None:
    check_results("ray", n_jobs=2)
    assert ray_instance.is_initialized()  # not started here, so not shut down here


def test_ray_job_error_surfaces(ray_instance: ModuleType) -> None:
    check_error("ray", n_jobs=2)
