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


def test_a_killed_scripted_collection_resumes_after_its_last_chunk_to_the_same_log(tmp_path: Path) -> None:
    import shutil

    from sb3_latent_bonus.envs.collect import collect_task_scripted

    whole = tmp_path / "whole"
    collect_task_scripted(whole, 3, steps=1000, chunk_size=300, seed=5)
    killed = tmp_path / "killed"
    shutil.copytree(whole, killed)
    # what a kill after the second chunk leaves: a manifest listing 2 chunks, an orphan third
    # chunk renamed just before the kill, a temporary file, no fourth chunk
    manifest = json.loads((killed / "manifest.json").read_text())
    kept = manifest["chunks"][:2]
    with np.load(killed / kept[-1]["file"]) as last:
        ended_before = sum(
            int((np.load(killed / c["file"])["terminated"] | np.load(killed / c["file"])["truncated"]).sum())
            for c in kept
        )
        assert len(last["episode"]) == 300
    manifest.update(
        chunks=kept,
        n_steps=600,
        n_rewarded=sum(c["n_rewarded"] for c in kept),
        n_episodes=ended_before,
        complete=False,
    )
    (killed / "manifest.json").write_text(json.dumps(manifest))
    (killed / "chunk_00003.npz").unlink()
    (killed / ".chunk_00003.npz.tmp").write_bytes(b"half")
    collect_task_scripted(killed, 3, steps=1000, chunk_size=300, seed=5, resume=True)
    assert sorted(f.name for f in killed.iterdir()) == sorted(f.name for f in whole.iterdir())
    a, b = load_task_log(whole), load_task_log(killed)
    for key in ("obs", "reward", "episode", "terminated", "truncated"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
    assert a.truncated[599]  # the kill fell on an episode's end: the resumed writer needed the next first obs
    for chunk in manifest["chunks"] + [{"file": "chunk_00002.npz"}, {"file": "chunk_00003.npz"}]:
        with np.load(whole / chunk["file"]) as x, np.load(killed / chunk["file"]) as y:
            assert x.files == y.files and "start_obs" in x.files
            for key in x.files:  # actions and first observations too
                np.testing.assert_array_equal(x[key], y[key])
    ma, mb = (json.loads((d / "manifest.json").read_text()) for d in (whole, killed))
    ma.pop("written_at"), mb.pop("written_at")
    assert ma == mb


def test_collect_prior_tasks_resumes_a_killed_scripted_log(tmp_path: Path) -> None:
    out = tmp_path / "prior"
    collect_prior_tasks(out, [0], 800, method="scripted", n_jobs=1)
    whole = load_task_log(out / "task_0")
    manifest = json.loads((out / "task_0" / "manifest.json").read_text())
    manifest["complete"] = False  # killed right before close(): every chunk is there
    (out / "task_0" / "manifest.json").write_text(json.dumps(manifest))
    collect_prior_tasks(out, [0], 800, method="scripted", n_jobs=1)
    again = load_task_log(out / "task_0")
    np.testing.assert_array_equal(whole.obs, again.obs)
    assert json.loads((out / "task_0" / "manifest.json").read_text())["complete"]
