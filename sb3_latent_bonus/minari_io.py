"""Prior-task logs to and from `Minari <https://minari.farama.org>`_ datasets.

Minari (``pip install "sb3-latent-bonus[minari]"``) is the standard format for offline RL data.
One Minari dataset holds one task; the mapping, for an episode of ``T`` steps:

==================== ============================== ==========================================
our log              Minari episode                 notes
==================== ============================== ==========================================
``obs`` (T rows)     ``observations[1:]``           the observation each step produced
start observation    ``observations[0]``            kept by :class:`~sb3_latent_bonus.data.RolloutLogger`
``action``           ``actions``                    as the env received them
``reward``           ``rewards``                    the *task* reward; or ``infos[reward_key][1:]``
``terminated``       ``terminations``
``truncated``        ``truncations``                an episode the log cut off (training ended
                                                    mid-episode) is marked truncated
``episode``          the episode's position
``task_id``          metadata ``task_id``           or the ``task_id`` argument on import
``metadata``         metadata ``sb3_latent_bonus``  factors, env id, how it was collected
==================== ============================== ==========================================

The encoder needs only ``observations[1:]`` and the task rewards, so any Minari dataset with
Box observations can train one: :meth:`PriorTaskDataset.from_minari
<sb3_latent_bonus.data.PriorTaskDataset.from_minari>`. Export needs logs that recorded actions
(``RolloutLogger`` and the pusher's ``collect`` do since 0.4).
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec

from sb3_latent_bonus.data import TaskLog, load_task_log, read_manifest, space_from_json
from sb3_latent_bonus.serialization import FormatError

if TYPE_CHECKING:
    from minari import MinariDataset

#: the metadata key under which an exported dataset keeps our manifest's metadata
METADATA_KEY = "sb3_latent_bonus"


def _minari() -> Any:
    try:
        import minari
    except ImportError:
        raise ImportError('Minari datasets need the minari extra: pip install "sb3-latent-bonus[minari]"') from None
    return minari


def _load(dataset: MinariDataset | str | os.PathLike[str]) -> MinariDataset:
    minari = _minari()
    if isinstance(dataset, minari.MinariDataset):
        return dataset
    path = Path(dataset)
    if (path / "data" / "metadata.json").is_file():  # a dataset folder, not an id
        return minari.MinariDataset(path / "data")
    if (path / "metadata.json").is_file():
        return minari.MinariDataset(path)
    return minari.load_dataset(str(dataset))


def minari_task_log(
    dataset: MinariDataset | str | os.PathLike[str],
    task_id: int | None = None,
    reward_key: str | None = None,
) -> TaskLog:
    """One task's steps read from a Minari dataset, as :func:`~sb3_latent_bonus.data.load_task_log`
    reads one of our logs.

    :param dataset: a :class:`minari.MinariDataset`, a local dataset id (under
        ``MINARI_DATASETS_PATH``), or a dataset folder. Nothing is downloaded.
    :param task_id: the task's id; by default the dataset metadata's ``task_id`` (written by
        :func:`export_minari`), else ``None``.
    :param reward_key: take the task reward from ``infos[reward_key]`` (a dataset collected with
        ``record_infos=True`` while training on a shaped reward) instead of ``rewards``.
    :raises ValueError: for observations that are not one Box (flatten Dict observations with
        ``gymnasium.wrappers.FlattenObservation`` before collecting), or a missing ``reward_key``.
    """
    data = _load(dataset)
    space = data.observation_space
    if not isinstance(space, spaces.Box):
        raise ValueError(
            f"dataset {data.id}: the encoder needs Box observations, got {space}; collect the dataset "
            "under gymnasium.wrappers.FlattenObservation"
        )
    metadata = dict(data.storage.metadata)
    obs, reward, terminated, truncated, episode = [], [], [], [], []
    for number, ep in enumerate(data.iterate_episodes()):
        observations = np.asarray(ep.observations, dtype=np.float32)
        n = len(ep.rewards)
        obs.append(observations[1 : n + 1].reshape(n, *space.shape))
        if reward_key is None:
            reward.append(np.asarray(ep.rewards, dtype=np.float32))
        else:
            if reward_key not in ep.infos:
                raise ValueError(
                    f"minari_task_log(reward_key={reward_key!r}): episode {ep.id} of {data.id} has no such info "
                    f"key (it has {sorted(ep.infos)}); collect with DataCollector(record_infos=True)"
                )
            values = np.asarray(ep.infos[reward_key], dtype=np.float32)
            reward.append(values[-n:])  # the reset's info comes first where infos were recorded
        terminated.append(np.asarray(ep.terminations, dtype=bool))
        truncated.append(np.asarray(ep.truncations, dtype=bool))
        episode.append(np.full(n, number, dtype=np.int64))
    if task_id is None and metadata.get("task_id") is not None:
        task_id = int(metadata["task_id"])
    ours = metadata.get(METADATA_KEY)
    meta = dict(ours) if isinstance(ours, dict) else {}
    meta["minari_dataset_id"] = data.id
    if not obs:
        shape = tuple(space.shape)
        empty = np.zeros((0, *shape), np.float32)
        return TaskLog(
            task_id,
            Path(str(data.storage.data_path)),
            empty,
            np.zeros(0, np.float32),
            np.zeros(0, np.int64),
            np.zeros(0, bool),
            np.zeros(0, bool),
            meta,
        )
    return TaskLog(
        task_id,
        Path(str(data.storage.data_path)),
        np.concatenate(obs),
        np.concatenate(reward),
        np.concatenate(episode),
        np.concatenate(terminated),
        np.concatenate(truncated),
        meta,
    )


def log_episodes(path: str | Path) -> list[dict[str, np.ndarray]]:
    """The whole episodes of one of our logs, in order of episode number: each a dict of
    ``observations`` (T+1, first observation included), ``actions``, ``rewards``,
    ``terminations`` and ``truncations`` (T each).

    :raises FormatError: the log recorded no actions or first observations.
    """
    path = Path(path)
    manifest = read_manifest(path)
    if manifest.get("action_space") is None:
        raise FormatError(
            f"{path} recorded no actions (written before 0.4, or with RolloutLogger(record_actions=False)); "
            "a Minari dataset needs them: log the prior task again"
        )
    log = load_task_log(path)
    starts: dict[int, np.ndarray] = {}
    actions = []
    for chunk in manifest["chunks"]:
        with np.load(path / chunk["file"], allow_pickle=False) as data:
            if not {"action", "start_obs", "start_episode"} <= set(data.files):
                raise FormatError(f"{path / chunk['file']} lacks the action arrays its manifest promises")
            if len(data["action"]) != chunk["n_steps"] or len(data["start_obs"]) != len(data["start_episode"]):
                raise FormatError(f"{path / chunk['file']}: its action arrays disagree with its steps")
            actions.append(data["action"])
            starts.update(zip(data["start_episode"].tolist(), data["start_obs"]))
    action = np.concatenate(actions) if actions else np.zeros((0,))
    order = np.argsort(log.episode, kind="stable")
    bounds = np.flatnonzero(np.diff(log.episode[order])) + 1
    episodes = []
    for rows in np.split(order, bounds) if len(order) else []:
        number = int(log.episode[rows[0]])
        if number not in starts:
            raise FormatError(f"{path}: episode {number} has no first observation in the log")
        truncations = log.truncated[rows].copy()
        if not (truncations[-1] or log.terminated[rows[-1]]):
            truncations[-1] = True  # the log ends mid-episode: the episode was cut off there
        episodes.append(
            {
                "observations": np.concatenate([starts[number][None], log.obs[rows]]),
                "actions": action[rows],
                "rewards": log.reward[rows].astype(np.float64),
                "terminations": log.terminated[rows].copy(),
                "truncations": truncations,
            }
        )
    return episodes


def export_minari(
    path: str | Path,
    dataset_id: str,
    author: str | None = None,
    description: str | None = None,
    data_format: str | None = None,
) -> MinariDataset:
    """Write one task log as a local Minari dataset (under ``MINARI_DATASETS_PATH``, else
    ``~/.minari/datasets``).

    :param path: a task log folder written by :class:`~sb3_latent_bonus.data.RolloutLogger`
        or the pusher's ``collect``.
    :param dataset_id: Minari's ``(namespace/)(env_name/)dataset_name-v(version)``; it must not
        exist yet.
    :param author: stored in the dataset's metadata.
    :param description: stored in the dataset's metadata.
    :param data_format: Minari's storage format (``"hdf5"``, its default, or ``"arrow"``).
    :raises FormatError: the log recorded no actions.
    """
    minari = _minari()
    from minari.data_collector import EpisodeBuffer

    path = Path(path)
    manifest = read_manifest(path)
    episodes = log_episodes(path)
    buffers = [EpisodeBuffer(id=k, **episode) for k, episode in enumerate(episodes)]
    shape = tuple(manifest["obs_shape"])
    metadata = dict(manifest.get("metadata") or {})
    with warnings.catch_warnings():
        # Minari advises an author, e-mail, permalink and eval env; what the log knows is passed
        warnings.filterwarnings("ignore", message=r".*(is set to None|no environment spec)", category=UserWarning)
        dataset = minari.create_dataset_from_buffers(
            dataset_id,
            buffers,
            env=_env_spec(metadata),
            observation_space=spaces.Box(-np.inf, np.inf, shape, np.float32),
            action_space=space_from_json(manifest["action_space"]),
            algorithm_name=str(metadata.get("algorithm", metadata.get("method", "unknown"))),
            author=author,
            description=description or f"sb3-latent-bonus prior-task log of task {manifest['task_id']} ({path})",
            data_format=data_format,
        )
    dataset.storage.update_metadata({"task_id": manifest["task_id"], METADATA_KEY: metadata})
    return dataset


def _env_spec(metadata: dict[str, Any]) -> EnvSpec | None:
    """The registered env of the log, with the task's kwargs (so that Minari's
    ``recover_environment`` makes that task), or ``None`` where the log names none."""
    env_id = metadata.get("env_id")
    if not isinstance(env_id, str) or env_id not in gym.registry:
        return None
    spec = gym.spec(env_id)
    return dataclasses.replace(spec, kwargs={**spec.kwargs, **dict(metadata.get("env_kwargs") or {})})


def export_minari_logs(
    root: str | Path,
    dataset_id: str = "sb3-latent-bonus/{name}-v0",
    **kwargs: Any,
) -> list[MinariDataset]:
    """:func:`export_minari` for every task log folder in ``root`` (or ``root`` itself).

    :param dataset_id: a template; ``{name}`` is the log folder's name and ``{task_id}`` its
        task id, e.g. ``"pusher/prior-task{task_id}-v0"``.
    """
    from sb3_latent_bonus.data import task_log_folders

    folders = task_log_folders(root)
    ids = [dataset_id.format(name=f.name, task_id=read_manifest(f)["task_id"]) for f in folders]
    if len(set(ids)) != len(ids):
        raise ValueError(f"dataset_id {dataset_id!r} gives the same id to several logs; use {{name}} or {{task_id}}")
    return [export_minari(f, i, **kwargs) for f, i in zip(folders, ids)]


def minari_task_logs(
    datasets: Sequence[MinariDataset | str | os.PathLike[str]],
    task_ids: Sequence[int | None] | None = None,
    reward_key: str | None = None,
) -> list[TaskLog]:
    """:func:`minari_task_log` for each of ``datasets`` (one per task)."""
    if task_ids is not None and len(task_ids) != len(datasets):
        raise ValueError(f"task_ids: {len(task_ids)} ids for {len(datasets)} datasets; give one per dataset")
    ids = list(task_ids) if task_ids is not None else [None] * len(datasets)
    return [minari_task_log(d, i, reward_key) for d, i in zip(datasets, ids)]
