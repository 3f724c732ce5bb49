from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from tests_support import log_counter_env
from toy_envs import CounterEnv

from sb3_latent_bonus.data import (
    LOG_FORMAT_VERSION,
    PriorTaskDataset,
    RolloutLogger,
    RolloutWriter,
    load_task_log,
    read_manifest,
)
from sb3_latent_bonus.serialization import FormatError
from sb3_latent_bonus.wrappers import VecLatentEntropyBonus


def _expected_counter_rows(n_envs: int, steps: int, length: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """What CounterEnv produces: obs t/10 for t = 1..length, repeating; reward 1 at t == 3."""
    t = (np.arange(steps) % length) + 1
    obs = np.stack([t / 10.0, np.full(steps, 0.5)], axis=1).astype(np.float32)
    reward = (t == 3).astype(np.float32)
    return np.repeat(obs, n_envs, axis=0), np.repeat(reward, n_envs)


@pytest.mark.parametrize("vec_normalize", [False, True], ids=["raw", "VecNormalize"])
def test_logger_records_exactly_what_the_env_produced(tmp_path: Path, vec_normalize: bool) -> None:
    log_counter_env(tmp_path / "task", vec_normalize)
    log = load_task_log(tmp_path / "task")
    obs, reward = _expected_counter_rows(3, 10)
    np.testing.assert_allclose(log.obs, obs, atol=1e-5 if vec_normalize else 0)  # raw, below VecNormalize
    np.testing.assert_array_equal(log.reward, reward)
    assert log.truncated.sum() == 6 and not log.terminated.any()  # terminal obs t=5 at the truncations
    np.testing.assert_allclose(log.obs[log.truncated][:, 0], 0.5, atol=1e-5)
    manifest = read_manifest(tmp_path / "task")
    assert manifest["task_id"] == 7 and manifest["complete"] and manifest["n_steps"] == 30
    assert manifest["n_episodes"] == 6 and manifest["n_rewarded"] == 6
    assert [c["n_steps"] for c in manifest["chunks"]] == [6, 6, 6, 6, 6]  # 7-step chunks hold 2 steps of 3 envs
    np.testing.assert_array_equal(log.episode[:6], [0, 1, 2, 0, 1, 2])  # one episode number per env
    np.testing.assert_array_equal(log.episode[15:18], [3, 4, 5])  # new numbers after the truncations
    with np.load(tmp_path / "task" / "chunk_00000.npz") as first:
        assert sorted(first.files) == [
            "action",
            "episode",
            "obs",
            "reward",
            "start_episode",
            "start_obs",
            "terminated",
            "truncated",
        ]
        np.testing.assert_array_equal(first["start_episode"], [0, 1, 2])  # the 3 episodes started in it
    log_counter_env(tmp_path / "obs-only", vec_normalize, record_actions=False)
    with np.load(tmp_path / "obs-only" / "chunk_00000.npz") as only:
        assert sorted(only.files) == ["episode", "obs", "reward", "terminated", "truncated"]


def test_logger_takes_the_task_reward_not_the_bonus(tmp_path: Path) -> None:
    venv = VecLatentEntropyBonus(make_vec_env(CounterEnv, n_envs=2), beta=10.0, scoring="step")
    algo = PPO("MlpPolicy", venv, n_steps=10, batch_size=20, n_epochs=1, seed=0, device="cpu")
    from sb3_latent_bonus import VAERetrainCallback

    algo.learn(40, callback=[VAERetrainCallback(), RolloutLogger(tmp_path / "t")])
    log = load_task_log(tmp_path / "t")
    np.testing.assert_array_equal(log.reward, _expected_counter_rows(2, 20)[1])


def test_reward_key_names_a_missing_key(tmp_path: Path) -> None:
    algo = PPO("MlpPolicy", make_vec_env(CounterEnv, n_envs=1), n_steps=10, batch_size=10, device="cpu")
    with pytest.raises(ValueError, match="reward_key='task_reward'"):
        algo.learn(10, callback=RolloutLogger(tmp_path / "t", reward_key="task_reward"))


def test_a_crash_mid_chunk_leaves_earlier_chunks_loadable(tmp_path: Path) -> None:
    writer = RolloutWriter(tmp_path / "t", 1, (2,), n_envs=1, chunk_size=4)
    writer.start_episodes()
    for i in range(10):
        writer.add(np.full((1, 2), i), np.array([i % 2]), np.array([False]), np.array([False]))
    # simulated crash: the process dies with 2 steps buffered and a half-written temporary file
    (tmp_path / "t" / ".chunk_00002.npz.tmp").write_bytes(b"partial")
    with pytest.warns(UserWarning, match=r"incomplete log .* 2 finished chunks, 8 steps"):
        log = load_task_log(tmp_path / "t")
    assert log.n_steps == 8
    np.testing.assert_array_equal(log.obs[:, 0], np.arange(8))
    assert not read_manifest(tmp_path / "t")["complete"]


def test_dataset_round_trip_repr_and_sampling(tmp_path: Path) -> None:
    for task in (3, 4):
        w = RolloutWriter(tmp_path / f"task_{task}", task, (3,), chunk_size=100)
        w.start_episodes()
        for i in range(50):
            w.add(np.full((1, 3), task + i / 100), np.array([float(i % 10 == 0)]), np.array([False]), np.array([False]))
        w.close()
    ds = PriorTaskDataset(tmp_path)
    assert ds.task_ids == [3, 4] and ds.obs_shape == (3,)
    assert repr(ds) == "PriorTaskDataset(n_tasks=2, obs_shape=(3,), steps=100 (50-50 per task), rewarded=10.0%-10.0%)"
    obs, reward = ds.sample(40, task=1, rng=np.random.default_rng(0), rewarded_fraction=0.5)
    assert obs.shape == (40, 3) and (reward[20:] == 1).all()
    np.testing.assert_array_equal(obs[:, 0] >= 4, True)


def test_dataset_refuses_bad_inputs(tmp_path: Path) -> None:
    def write(name: str, shape: tuple[int, ...], rewards: list[float]) -> Path:
        w = RolloutWriter(tmp_path / name, 0, shape)
        w.start_episodes()
        for r in rewards:
            w.add(np.zeros((1, *shape)), np.array([r]), np.array([False]), np.array([False]))
        w.close()
        return tmp_path / name

    a, b = write("a", (3,), [1.0, 0.0]), write("b", (4,), [1.0])
    with pytest.raises(ValueError, match=r"different observation shapes: .*b.* has \(4,\), .*a.* has \(3,\)"):
        PriorTaskDataset([a, b])
    with pytest.raises(ValueError, match="no rewarded step"):
        PriorTaskDataset([write("zero", (3,), [0.0, 0.0])])
    with pytest.warns(UserWarning, match="no rewarded step"):
        PriorTaskDataset([tmp_path / "zero"], require_rewards=False)
    with pytest.raises(ValueError, match="is empty"):
        PriorTaskDataset([write("empty", (3,), [])])
    with pytest.raises(ValueError, match="at least one"):
        PriorTaskDataset([])
    with pytest.raises(FileNotFoundError, match="no rollout logs"):
        PriorTaskDataset(tmp_path / "nothing_here")
    (tmp_path / "notours").mkdir()
    (tmp_path / "notours" / "manifest.json").write_text(json.dumps({"format": "something else"}))
    with pytest.raises(FormatError, match="not a rollout log manifest"):
        load_task_log(tmp_path / "notours")
    manifest = json.loads((a / "manifest.json").read_text())
    manifest["format_version"] = LOG_FORMAT_VERSION + 1
    (a / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(FormatError, match="format version 2"):
        load_task_log(a)
    with pytest.raises(FileExistsError, match="already holds a rollout log"):
        RolloutWriter(b, 0, (4,))


def test_memory_is_bounded_by_one_chunk(tmp_path: Path) -> None:
    import tracemalloc

    n_envs, obs_dim = 100, 18
    writer = RolloutWriter(tmp_path / "big", 0, (obs_dim,), n_envs=n_envs, chunk_size=20_000)
    obs = np.random.default_rng(0).random((n_envs, obs_dim), dtype=np.float32)
    flags = np.zeros(n_envs, dtype=bool)
    writer.start_episodes()
    tracemalloc.start()
    for _ in range(3000):  # 300k steps = 15 chunks
        writer.add(obs, flags.astype(np.float32), flags, flags)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    writer.close()
    assert writer.total_steps == 300_000 and len(read_manifest(tmp_path / "big")["chunks"]) == 15
    # One chunk is 20k x 18 float32 = 1.4 MB (preallocated); flushing copies it once into the npz.
    assert peak < 8 * 2**20


def test_the_logger_stores_the_factors_it_is_given(tmp_path: Path) -> None:
    algo = PPO("MlpPolicy", make_vec_env(CounterEnv, n_envs=1), n_steps=10, batch_size=10, device="cpu")
    algo.learn(10, callback=RolloutLogger(tmp_path / "t", factors={"time": slice(0, 1), "offset": [1]}))
    ds = PriorTaskDataset(tmp_path / "t")
    assert ds.factors == {"time": [0], "offset": [1]}
    assert ds.metadata["algorithm"] == "PPO"


def _complete_log(root: Path) -> Path:
    w = RolloutWriter(root / "t", 1, (2,), n_envs=1, chunk_size=4)
    w.start_episodes()
    for i in range(8):
        w.add(np.full((1, 2), i), np.array([i % 2]), np.array([False]), np.array([False]))
    w.close()
    return root / "t"


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda m: m.pop("chunks"), r"lacks \['chunks'\]"),
        (lambda m: m.update(obs_shape=[3]), r"observations of shape \(2,\); the manifest says 4 steps of shape \(3,\)"),
        (lambda m: m.update(obs_shape="2"), "obs_shape must be a list of positive ints"),
        (lambda m: m.update(n_steps=9), "n_steps is 9 but its chunks hold 8"),
        (lambda m: m["chunks"][0].update(file="../elsewhere.npz"), "must name a file inside the log folder"),
        (lambda m: m["chunks"][0].update(n_steps=3), "n_steps is 8 but its chunks hold 7"),
        (lambda m: m.update(chunks={}), "chunks must be a list"),
    ],
)
def test_hand_edited_manifests_are_refused(tmp_path: Path, edit: object, match: str) -> None:
    folder = _complete_log(tmp_path)
    manifest = json.loads((folder / "manifest.json").read_text())
    edit(manifest)  # type: ignore[operator]
    (folder / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(FormatError, match=match):
        load_task_log(folder)


def test_truncated_missing_and_mismatched_chunks_are_refused(tmp_path: Path) -> None:
    folder = _complete_log(tmp_path)
    data = (folder / "chunk_00001.npz").read_bytes()
    (folder / "chunk_00001.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(FormatError, match=r"chunk_00001.npz is not a readable log chunk \(BadZipFile"):
        load_task_log(folder)
    (folder / "chunk_00001.npz").unlink()
    with pytest.raises(FormatError, match=r"chunk_00001\.npz is listed in the manifest but missing"):
        load_task_log(folder)
    np.savez(
        folder / "chunk_00001.npz",
        obs=np.zeros((4, 2)),
        reward=np.zeros(3),
        episode=np.zeros(4),
        terminated=np.zeros(4, bool),
        truncated=np.zeros(4, bool),
    )
    with pytest.raises(FormatError, match=r"arrays of lengths .*'reward': 3"):
        load_task_log(folder)
