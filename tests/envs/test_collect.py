from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sb3_latent_bonus.data import PriorTaskDataset, load_task_log
from sb3_latent_bonus.envs import ObjectPusherEnv, PusherTask
from sb3_latent_bonus.envs.collect import DenseShapingWrapper, collect_prior_tasks


def test_shaping_adds_the_distances_and_keeps_the_task_reward() -> None:
    task = PusherTask(objects=((0.0, 0.0), (0.6, 0.6), (-0.6, 0.6)), pusher=(-0.3, 0.0), goal=(0.05, 0.0))
    env = DenseShapingWrapper(ObjectPusherEnv(task=task, n_objects=3), scale=0.1)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.zeros(2, np.float32))
    assert info["task_reward"] == pytest.approx(0.5)  # linear reward at d = 0.05
    assert reward == pytest.approx(0.5 - 0.1 * (0.3 + 0.05), rel=1e-6)
    with pytest.raises(ValueError, match="needs an ObjectPusherEnv"):
        from toy_envs import CounterEnv

        DenseShapingWrapper(CounterEnv())


def test_scripted_collection_is_resumable_and_readable(tmp_path: Path) -> None:
    seen = []
    results = collect_prior_tasks(tmp_path, [0, 1], 600, method="scripted", n_jobs=1, progress=seen.append)
    assert [r.task_id for r in results] == [0, 1] and all(r.n_steps == 600 for r in results)
    assert all(r.rewarded_fraction > 0 for r in results)
    ds = PriorTaskDataset(tmp_path)
    assert ds.task_ids == [0, 1] and ds.obs_shape == (18,)
    log = load_task_log(tmp_path / "task_0")
    assert log.truncated.sum() == 6  # 100-step episodes
    again = collect_prior_tasks(tmp_path, [0, 1], 600, method="scripted", n_jobs=1)
    assert [r.seconds for r in again] == [0.0, 0.0]  # complete logs are not collected again
    summary = json.loads((tmp_path / "collect_summary.json").read_text())
    assert summary["method"] == "scripted" and len(summary["tasks"]) == 2


def test_distractor_layouts_vary_per_episode_by_default(tmp_path: Path) -> None:
    collect_prior_tasks(tmp_path, [3], 300, method="scripted", n_jobs=1)
    log = load_task_log(tmp_path / "task_3")
    firsts = log.obs[[0, 100, 200], 2:14]
    assert not np.allclose(firsts[0], firsts[1]) and not np.allclose(firsts[1], firsts[2])


def test_ppo_collection_logs_the_sparse_task_reward(tmp_path: Path) -> None:
    with pytest.warns(UserWarning, match="no rewarded step"):  # 512 steps solve nothing
        (result,) = collect_prior_tasks(tmp_path, [0], 512, method="ppo", n_jobs=1, n_envs=2)
    log = load_task_log(tmp_path / "task_0")
    assert result.n_steps == log.n_steps == 512
    # The shaped training reward is negative almost everywhere; the log holds the sparse one.
    assert ((log.reward >= 0) & (log.reward <= 1)).all()
    assert (log.reward == 0).mean() > 0.9


def test_bad_collect_arguments() -> None:
    with pytest.raises(ValueError, match="method must be one of"):
        collect_prior_tasks("x", [0], method="magic")
    with pytest.raises(ValueError, match="task_ids is empty"):
        collect_prior_tasks("x", [])
