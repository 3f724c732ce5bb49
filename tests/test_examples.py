"""The examples run (at the small scale CI affords)."""

from __future__ import annotations

import importlib.util
import json
import warnings
from pathlib import Path
from types import ModuleType

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_own_task_family_runs_the_whole_path_at_ci_scale(tmp_path: Path) -> None:
    example = _load("own_task_family")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # 2,048 PPO steps may leave a prior task unrewarded
        summary = example.main(["--scale", "ci", "--out", str(tmp_path)])
    assert set(summary["first_success"]) == {"latent", "full", "none"}
    assert set(summary["sensitivity_share"]) == {"agent", "lever"}
    assert abs(sum(summary["sensitivity_share"].values()) - 1.0) < 1e-2
    assert json.loads((tmp_path / "summary.json").read_text())["scale"] == "ci"
    assert (tmp_path / "encoder.pt").exists() and len(list((tmp_path / "prior").glob("task_*"))) == 3


def test_the_family_hides_its_goal_and_ignores_the_lever() -> None:
    import numpy as np

    example = _load("own_task_family")
    env = example.LeverGoalEnv(task_id=5)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (4,) and np.all(obs[:2] == 0)  # no goal in the observation
    env.state[:2] = env.goal
    _, reward, *_, info = env.step(np.array([0.0, 0.0, 1.0]))  # move the lever only
    assert reward == 1.0 and info["sparse_reward"] == 1.0
    shaped = example.LeverGoalEnv(task_id=5, shaped=True)
    shaped.reset(seed=0)
    _, reward, *_, info = shaped.step(np.array([1.0, 0.0, -1.0]))
    assert reward == pytest.approx(-np.linalg.norm(shaped.state[:2] - shaped.goal)) and info["sparse_reward"] == 0.0
