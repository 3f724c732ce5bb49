from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from tests_support import log_counter_env
from toy_envs import CounterEnv, DictEnv

from sb3_latent_bonus.data import PriorTaskDataset, RolloutLogger, RolloutWriter, load_task_log, read_manifest
from sb3_latent_bonus.serialization import FormatError

minari = pytest.importorskip("minari")

from sb3_latent_bonus.minari_io import export_minari, export_minari_logs, log_episodes  # noqa: E402


def _rows(log: object) -> np.ndarray:
    """A log's steps as rows ordered by (episode, position in the log): comparable across row orders."""
    order = np.argsort(log.episode, kind="stable")  # type: ignore[attr-defined]
    return np.column_stack([log.obs[order], log.reward[order], log.terminated[order]])  # type: ignore[attr-defined]


@pytest.mark.parametrize("vec_normalize", [False, True], ids=["raw", "VecNormalize"])
def test_logger_keeps_actions_and_first_observations(tmp_path: Path, vec_normalize: bool) -> None:
    log_counter_env(tmp_path / "task", vec_normalize)
    assert read_manifest(tmp_path / "task")["action_space"]["type"] == "Box"
    episodes = log_episodes(tmp_path / "task")
    assert len(episodes) == 6  # 3 envs x 2 episodes of 5 steps
    for ep in episodes:
        expected = np.stack([np.arange(6) / 10.0, np.full(6, 0.5)], axis=1)  # the reset obs t=0 first
        np.testing.assert_allclose(ep["observations"], expected, atol=1e-5 if vec_normalize else 0)
        assert ep["actions"].shape == (5, 1) and np.all(np.abs(ep["actions"]) <= 1)  # clipped, as the env got them
        np.testing.assert_array_equal(ep["truncations"], [False] * 4 + [True])


def test_a_pusher_log_round_trips_through_minari(tmp_path: Path) -> None:
    from sb3_latent_bonus.envs.collect import collect_task_scripted

    collect_task_scripted(tmp_path / "logs" / "task_3", 3, steps=1_234, chunk_size=500)
    log = load_task_log(tmp_path / "logs" / "task_3")
    dataset = export_minari(tmp_path / "logs" / "task_3", "pusher/prior-task3-v0")
    assert (dataset.total_episodes, dataset.total_steps) == (13, 1_234)

    back = PriorTaskDataset.from_minari("pusher/prior-task3-v0").tasks[0]
    assert back.task_id == 3 and back.metadata["factors"] == log.metadata["factors"]
    np.testing.assert_array_equal(back.obs, log.obs)  # one env: even the row order is the log's
    np.testing.assert_array_equal(back.reward, log.reward)
    np.testing.assert_array_equal(back.terminated, log.terminated)
    np.testing.assert_array_equal(back.episode, log.episode)
    # the last episode was cut off by the end of the log: Minari marks it truncated
    np.testing.assert_array_equal(np.flatnonzero(back.truncated != log.truncated), [1_233])

    # the recovered env is the task's; the recorded actions replayed from the recorded first
    # observation give the same episode
    replay = dataset.recover_environment().unwrapped
    first, _ = replay.reset(seed=0)
    episode = dataset[0]
    np.testing.assert_array_equal(episode.observations[0], first)
    produced = [replay.step(a)[0] for a in episode.actions]
    np.testing.assert_array_equal(np.asarray(produced), episode.observations[1:])


def test_a_vectorised_log_round_trips_up_to_row_order(tmp_path: Path) -> None:
    algo = PPO("MlpPolicy", make_vec_env(CounterEnv, n_envs=2), n_steps=8, batch_size=16, n_epochs=1, device="cpu")
    algo.learn(32, callback=RolloutLogger(tmp_path / "logs" / "a", task_id=11))
    export_minari_logs(tmp_path / "logs", "toy/{name}-task{task_id}-v0")
    back = PriorTaskDataset.from_minari(["toy/a-task11-v0"]).tasks[0]
    log = load_task_log(tmp_path / "logs" / "a")
    assert back.task_id == 11
    np.testing.assert_array_equal(_rows(back), _rows(log))


def _user_dataset(dataset_id: str, env: object, n_episodes: int, record_infos: bool = True) -> None:
    """A user's own Minari dataset: random actions, the sparse reward in the infos (what
    ``DataCollector(record_infos=True)`` stores: the reset's info first, then one per step)."""
    from minari.data_collector import EpisodeBuffer

    buffers = []
    for k in range(n_episodes):
        obs, info = env.reset(seed=k)  # type: ignore[attr-defined]
        observations, actions, rewards, ends, infos = [obs], [], [], [], [info]
        while True:
            action = env.action_space.sample()  # type: ignore[attr-defined]
            obs, reward, terminated, truncated, info = env.step(action)  # type: ignore[attr-defined]
            observations.append(obs), actions.append(action), rewards.append(reward), infos.append(info)
            ends.append((terminated, truncated))
            if terminated or truncated:
                break
        keys = set().union(*infos)
        buffers.append(
            EpisodeBuffer(
                id=k,
                observations=observations if isinstance(obs, dict) else np.asarray(observations),
                actions=np.asarray(actions),
                rewards=rewards,
                terminations=[e[0] for e in ends],
                truncations=[e[1] for e in ends],
                infos={key: np.asarray([i.get(key, 0.0) for i in infos]) for key in keys} if record_infos else None,
            )
        )
    if isinstance(obs, dict):
        buffers = [
            EpisodeBuffer(
                id=b.id,
                observations={"a": np.asarray([o["a"] for o in b.observations])},
                actions=b.actions,
                rewards=b.rewards,
                terminations=b.terminations,
                truncations=b.truncations,
            )
            for b in buffers
        ]
    minari.create_dataset_from_buffers(
        dataset_id,
        buffers,
        observation_space=env.observation_space,  # type: ignore[attr-defined]
        action_space=env.action_space,  # type: ignore[attr-defined]
        algorithm_name="random",
    )


class _Shaped(CounterEnv):
    """CounterEnv trained on a shaped reward (+0.25 per step), the sparse one in ``info``."""

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        obs, reward, terminated, truncated, _ = super().step(action)
        return obs, reward + 0.25, terminated, truncated, {"task_reward": reward}


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_a_users_dataset_trains_with_its_info_reward(tmp_path: Path) -> None:
    _user_dataset("toy/collected-v0", _Shaped(), n_episodes=3)
    shaped = PriorTaskDataset.from_minari("toy/collected-v0", task_ids=[5]).tasks[0]
    sparse = PriorTaskDataset.from_minari("toy/collected-v0", reward_key="task_reward").tasks[0]
    assert shaped.task_id == 5 and sparse.task_id is None and sparse.n_steps == 15
    np.testing.assert_array_equal(sparse.reward, np.tile([0, 0, 1, 0, 0], 3))
    np.testing.assert_allclose(shaped.reward, sparse.reward + 0.25)
    np.testing.assert_allclose(sparse.obs[:5, 0], [0.1, 0.2, 0.3, 0.4, 0.5])
    np.testing.assert_array_equal(sparse.episode, np.repeat([0, 1, 2], 5))
    with pytest.raises(ValueError, match=r"reward_key='nope'.*record_infos"):
        PriorTaskDataset.from_minari("toy/collected-v0", reward_key="nope")
    with pytest.raises(ValueError, match="task_ids: 2 ids for 1 datasets"):
        PriorTaskDataset.from_minari("toy/collected-v0", task_ids=[1, 2])


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_dict_observations_are_refused_with_the_wrapper_to_use(tmp_path: Path) -> None:
    class Steps(DictEnv):
        def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
            return {"a": np.zeros(2, np.float32)}, 1.0, True, False, {}

    _user_dataset("toy/dict-v0", Steps(), n_episodes=1, record_infos=False)
    with pytest.raises(ValueError, match="FlattenObservation"):
        PriorTaskDataset.from_minari("toy/dict-v0")


def test_a_log_without_actions_is_refused(tmp_path: Path) -> None:
    writer = RolloutWriter(tmp_path / "t", 1, (2,))
    writer.start_episodes()
    writer.add(np.zeros((1, 2)), np.ones(1), np.array([True]), np.array([False]))
    writer.close()
    with pytest.raises(FormatError, match="recorded no actions"):
        export_minari(tmp_path / "t", "toy/none-v0")


def test_a_writer_with_actions_needs_them(tmp_path: Path) -> None:
    import gymnasium as gym

    writer = RolloutWriter(tmp_path / "t", 1, (2,), action_space=gym.spaces.Discrete(3))
    with pytest.raises(ValueError, match="first observation"):
        writer.start_episodes()
    writer.start_episodes(obs=np.zeros((1, 2)))
    with pytest.raises(ValueError, match=r"actions=\.\.\., next_start_obs=\.\.\."):
        writer.add(np.zeros((1, 2)), np.ones(1), np.array([True]), np.array([False]))
    with pytest.raises(ValueError, match="action_space: a log records Box, Discrete or MultiDiscrete"):
        RolloutWriter(tmp_path / "u", 1, (2,), action_space=gym.spaces.Dict({"a": gym.spaces.Discrete(2)}))


def test_one_id_for_several_logs_is_refused(tmp_path: Path) -> None:
    from sb3_latent_bonus.envs.collect import collect_task_scripted

    for k in (1, 2):
        collect_task_scripted(tmp_path / "logs" / f"task_{k}", k, steps=50)
    with pytest.raises(ValueError, match="same id to several logs"):
        export_minari_logs(tmp_path / "logs", "toy/prior-v0")


def test_cli_exports_and_trains_an_encoder_from_minari(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from sb3_latent_bonus.cli import main
    from sb3_latent_bonus.encoder import MultiHeadRewardNet
    from sb3_latent_bonus.envs.collect import collect_task_scripted

    for k in (1, 2):
        collect_task_scripted(tmp_path / "logs" / f"task_{k}", k, steps=400)
    assert main(["export-minari", str(tmp_path / "logs"), "--dataset-id", "pusher/prior-{task_id}-v0"]) == 0
    assert "pusher/prior-1-v0: 4 episodes, 400 steps" in capsys.readouterr().out
    out = tmp_path / "enc.pt"
    ids = "pusher/prior-1-v0,pusher/prior-2-v0"
    args = ["train-encoder", ids, "--minari", "--out", str(out), "--epochs", "1", "--steps-per-epoch", "2"]
    assert main(args) == 0
    net = MultiHeadRewardNet.load(out)
    assert net.head_b2.shape == (2,) and len(net.input_index) == 16  # no-goal read from the exported factors
