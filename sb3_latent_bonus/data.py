"""Logs of prior-task rollouts: the chunked on-disk format, its writer, the SB3 callback that
fills it, and the dataset that reads it back.

On-disk format (version 1), one folder per task::

    manifest.json          format, format_version, task_id, obs_shape, chunk list, totals, metadata
    chunk_00000.npz        one chunk of steps, NumPy arrays (read with numpy alone):
        obs        (n, *obs_shape) float32  the observation each step produced (the terminal
                                            observation at an episode end)
        reward     (n,)            float32  the task reward of that step (never a bonus)
        terminated (n,)            bool
        truncated  (n,)            bool
        episode    (n,)            int64    episode number, unique within the log
      and, where the writer was given an action space (:class:`RolloutLogger` always is):
        action      (n, *action_shape)        the action of each step (as the env received it)
        start_obs   (m, *obs_shape) float32   the first observation of each episode started
        start_episode (m,)          int64     since the previous chunk, and its episode number

The encoder reads ``obs`` and ``reward`` only; actions and first observations make a log a
whole trajectory dataset (:func:`sb3_latent_bonus.minari_io.export_minari`). The manifest then
holds ``action_space`` (Box, Discrete or MultiDiscrete, see :func:`space_to_json`). Logs
written before version 0.2 also hold ``env``, ``reset_obs`` and ``reset_episode`` arrays, which
nothing reads; they load as any other.

Each chunk is written to a temporary file and renamed, then the manifest is rewritten the same
way: a run killed midway leaves every chunk the manifest lists readable.
"""

from __future__ import annotations

import io
import json
import re
import time
import warnings
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecNormalize, unwrap_vec_wrapper

from sb3_latent_bonus.serialization import FormatError, atomic_write_bytes, atomic_write_text

LOG_FORMAT = "sb3-latent-bonus/prior-task-log"
LOG_FORMAT_VERSION = 1
MANIFEST = "manifest.json"


_WRITER_FILE = re.compile(r"manifest\.json|chunk_\d+\.npz|\..+\.tmp")


def space_to_json(space: spaces.Space) -> dict[str, Any] | None:
    """A JSON description of a Box, Discrete or MultiDiscrete space (``None`` for other
    spaces, whose actions a log does not record); :func:`space_from_json` reverses it.

    >>> space_to_json(spaces.Discrete(3))
    {'type': 'Discrete', 'n': 3, 'start': 0}
    """
    if isinstance(space, spaces.Box):
        return {
            "type": "Box",
            "low": space.low.tolist(),
            "high": space.high.tolist(),
            "shape": list(space.shape),
            "dtype": str(space.dtype),
        }
    if isinstance(space, spaces.Discrete):
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    if isinstance(space, spaces.MultiDiscrete):
        return {"type": "MultiDiscrete", "nvec": space.nvec.tolist()}
    return None


def space_from_json(description: dict[str, Any]) -> spaces.Space:
    """The space :func:`space_to_json` described.

    :raises FormatError: for a description it did not write.
    """
    kind = description.get("type") if isinstance(description, dict) else None
    try:
        if kind == "Box":
            return spaces.Box(
                np.asarray(description["low"], dtype=description["dtype"]),
                np.asarray(description["high"], dtype=description["dtype"]),
                shape=tuple(description["shape"]),
                dtype=description["dtype"],
            )
        if kind == "Discrete":
            return spaces.Discrete(int(description["n"]), start=int(description.get("start", 0)))
        if kind == "MultiDiscrete":
            return spaces.MultiDiscrete(np.asarray(description["nvec"], dtype=np.int64))
    except (KeyError, TypeError, ValueError) as exc:
        raise FormatError(f"not a space description: {description!r} ({exc})") from None
    raise FormatError(f"not a space description: {description!r}")


def is_writer_file(name: str) -> bool:
    """True for the names a :class:`RolloutWriter` writes: its manifest, chunks and the
    temporary files of its atomic writes (what a killed writer may leave behind)."""
    return _WRITER_FILE.fullmatch(name) is not None


class RolloutWriter:
    """Streams steps of a VecEnv to a task log folder in chunks of bounded size.

    :param path: the task's folder (created; must not hold another log).
    :param task_id: the task's id, stored in the manifest.
    :param obs_shape: shape of one observation.
    :param n_envs: number of envs whose steps are written.
    :param chunk_size: steps per chunk (memory is bounded by one chunk).
    :param metadata: JSON-serialisable extra information (env id, algorithm, ...).
    :param action_space: record each step's action and each episode's first observation too
        (a Box, Discrete or MultiDiscrete space); then :meth:`add` needs ``actions`` and
        :meth:`start_episodes` needs ``obs``.
    """

    def __init__(
        self,
        path: str | Path,
        task_id: int | None,
        obs_shape: Sequence[int],
        n_envs: int = 1,
        chunk_size: int = 50_000,
        metadata: dict[str, Any] | None = None,
        action_space: spaces.Space | None = None,
    ) -> None:
        if (Path(path) / MANIFEST).exists():
            raise FileExistsError(f"{path} already holds a rollout log; choose another folder or delete it")
        action_json = None
        if action_space is not None:
            action_json = space_to_json(action_space)
            if action_json is None:
                raise ValueError(
                    f"action_space: a log records Box, Discrete or MultiDiscrete actions, got {action_space}; "
                    "pass action_space=None to log observations and rewards only"
                )
        Path(path).mkdir(parents=True, exist_ok=True)
        self._setup(path, task_id, obs_shape, n_envs, chunk_size, metadata, action_json)
        self._write_manifest(complete=False)

    def _setup(
        self,
        path: str | Path,
        task_id: int | None,
        obs_shape: Sequence[int],
        n_envs: int,
        chunk_size: int,
        metadata: dict[str, Any] | None,
        action_space: dict[str, Any] | None = None,
    ) -> None:
        """The state of an empty writer (shared by a new log and :meth:`resume`)."""
        if chunk_size < 1:
            raise ValueError(f"chunk_size must be >= 1, got {chunk_size}")
        self.path = Path(path)
        self.task_id = task_id
        self.obs_shape = tuple(int(s) for s in obs_shape)
        self.n_envs = n_envs
        self.chunk_size = chunk_size
        self.metadata = dict(metadata or {})
        self._obs = np.zeros((chunk_size, *self.obs_shape), dtype=np.float32)
        self._reward = np.zeros(chunk_size, dtype=np.float32)
        self._terminated = np.zeros(chunk_size, dtype=bool)
        self._truncated = np.zeros(chunk_size, dtype=bool)
        self._episode = np.zeros(chunk_size, dtype=np.int64)
        self.action_space = action_space
        self._action: np.ndarray | None = None
        if action_space is not None:
            space = space_from_json(action_space)
            self._action = np.zeros((chunk_size, *(space.shape or ())), dtype=space.dtype)
        self._start_obs: list[np.ndarray] = []
        self._start_episode: list[int] = []
        self._n = 0
        self._chunks: list[dict[str, Any]] = []
        self._next_episode = 0
        self._current = np.full(n_envs, -1, dtype=np.int64)
        self.total_steps = 0
        self.total_rewarded = 0
        self.total_episodes = 0

    @classmethod
    def resume(cls, path: str | Path, chunk_size: int = 50_000) -> RolloutWriter:
        """Continue an incomplete (killed) log of one env after its last complete chunk.

        Files a killed writer left that its manifest does not list (an orphan chunk renamed
        just before the kill, temporary files) are deleted; the listed chunks are kept. The
        writer continues the episode that was running at the last chunk's end, so a resumed
        log that is fed the same steps from there on equals an uninterrupted one. Where that
        chunk ended an episode and the log records actions, the next episode's first
        observation is not in the log: call :meth:`start_episodes` with it before :meth:`add`
        (:attr:`awaiting_start` is then true).

        :raises FormatError: the log is complete, or it was written by more than one env.
        """
        path = Path(path)
        manifest = read_manifest(path)
        if manifest.get("complete"):
            raise FormatError(f"{path} holds a complete log; nothing to resume")
        if manifest.get("n_envs", 1) != 1:
            raise FormatError(f"{path} was written by {manifest['n_envs']} envs; only one-env logs resume")
        listed = {MANIFEST, *(c["file"] for c in manifest["chunks"])}
        for f in path.iterdir():
            if f.name not in listed and is_writer_file(f.name):
                f.unlink()
        writer = cls.__new__(cls)
        writer._setup(
            path,
            manifest["task_id"],
            manifest["obs_shape"],
            1,
            chunk_size,
            manifest.get("metadata"),
            manifest.get("action_space"),
        )
        writer._chunks = [dict(c) for c in manifest["chunks"]]
        writer.total_steps, writer.total_rewarded = manifest["n_steps"], manifest["n_rewarded"]
        writer.total_episodes = int(manifest.get("n_episodes", 0))
        if writer._chunks:
            with np.load(path / writer._chunks[-1]["file"], allow_pickle=False) as last:
                episode, ended = int(last["episode"][-1]), bool(last["terminated"][-1] or last["truncated"][-1])
            writer._next_episode = episode + 1
            if ended and writer._action is None:
                writer.start_episodes()
            elif not ended:
                writer._current[0] = episode
        writer._write_manifest(complete=False)
        return writer

    @property
    def awaiting_start(self) -> bool:
        """True while some env has no running episode (before the first :meth:`start_episodes`)."""
        return bool((self._current < 0).any())

    def start_episodes(self, envs: Sequence[int] | None = None, obs: np.ndarray | None = None) -> None:
        """Start a new episode (a new episode number) in each of ``envs`` (all by default).

        :param obs: the first observation of each of those episodes, ``(len(envs), *obs_shape)``;
            needed when the writer records actions, ignored otherwise.
        """
        envs = list(range(self.n_envs)) if envs is None else list(envs)
        if self._action is not None:
            if obs is None:
                raise ValueError(
                    "start_episodes(obs=...): this writer records actions, so it needs each episode's first observation"
                )
            first = np.asarray(obs, dtype=np.float32).reshape(len(envs), *self.obs_shape)
        for k, i in enumerate(envs):
            self._current[i] = self._next_episode
            if self._action is not None:
                self._start_obs.append(first[k].copy())
                self._start_episode.append(self._next_episode)
            self._next_episode += 1

    def add(
        self,
        produced_obs: np.ndarray,
        rewards: np.ndarray,
        terminated: np.ndarray,
        truncated: np.ndarray,
        actions: np.ndarray | None = None,
        next_start_obs: np.ndarray | None = None,
    ) -> None:
        """Write one step of every env; an env whose episode ended starts a new one.

        :param produced_obs: ``(n_envs, *obs_shape)``, the observations the step produced
            (terminal observations where an episode ended).
        :param rewards: the task rewards of the step.
        :param terminated: episode ended by the env.
        :param truncated: episode ended by a time limit.
        :param actions: the step's actions, ``(n_envs, *action_shape)``; needed when the writer
            records actions.
        :param next_start_obs: ``(n_envs, *obs_shape)``, the observations the envs hold after
            the step (after the auto-reset where an episode ended): the first observations of
            the episodes that start; needed when the writer records actions.
        """
        if self.awaiting_start:
            raise RuntimeError("RolloutWriter.add before start_episodes: start the first episodes first")
        if self._action is not None and (actions is None or next_start_obs is None):
            raise ValueError(
                "RolloutWriter.add(actions=..., next_start_obs=...): this writer records actions and "
                "first observations (it was made with action_space)"
            )
        n = self.n_envs
        if self._n + n > self.chunk_size:
            self.flush()
        sl = slice(self._n, self._n + n)
        self._obs[sl] = produced_obs
        self._reward[sl] = rewards
        self._terminated[sl] = terminated
        self._truncated[sl] = truncated
        self._episode[sl] = self._current
        if self._action is not None:
            self._action[sl] = np.asarray(actions).reshape(self._action[sl].shape)
        self._n += n
        ended = np.flatnonzero(np.logical_or(terminated, truncated))
        self.total_episodes += len(ended)
        if self._n + n > self.chunk_size:
            self.flush()  # before the new episodes start: a first observation goes with its episode's chunk
        if len(ended):
            first = None if next_start_obs is None else np.asarray(next_start_obs)[ended]
            self.start_episodes(ended.tolist(), first)

    def flush(self) -> None:
        """Write the steps buffered so far as a chunk, atomically, and update the manifest."""
        if self._n == 0:
            return
        n = self._n
        name = f"chunk_{len(self._chunks):05d}.npz"
        arrays = {
            "obs": self._obs[:n],
            "reward": self._reward[:n],
            "terminated": self._terminated[:n],
            "truncated": self._truncated[:n],
            "episode": self._episode[:n],
        }
        if self._action is not None:
            arrays["action"] = self._action[:n]
            arrays["start_obs"] = np.asarray(self._start_obs, np.float32).reshape(-1, *self.obs_shape)
            arrays["start_episode"] = np.asarray(self._start_episode, np.int64)
        buffer = io.BytesIO()
        np.savez(buffer, **arrays)  # type: ignore[arg-type]
        atomic_write_bytes(self.path / name, buffer.getvalue())
        self._start_obs, self._start_episode = [], []
        rewarded = int((self._reward[:n] > 0).sum())
        self._chunks.append({"file": name, "n_steps": n, "n_rewarded": rewarded})
        self.total_steps += n
        self.total_rewarded += rewarded
        self._n = 0
        self._write_manifest(complete=False)

    def close(self) -> None:
        """Flush and mark the log complete."""
        self.flush()
        self._write_manifest(complete=True)

    def _write_manifest(self, complete: bool) -> None:
        manifest = {
            "format": LOG_FORMAT,
            "format_version": LOG_FORMAT_VERSION,
            "task_id": self.task_id,
            "obs_shape": list(self.obs_shape),
            "obs_dtype": "float32",
            "n_envs": self.n_envs,
            "chunks": self._chunks,
            "n_steps": self.total_steps,
            "n_rewarded": self.total_rewarded,
            "n_episodes": self.total_episodes,
            "action_space": self.action_space,
            "complete": complete,
            "written_at": time.strftime("%Y-%m-%dT%H:%M:%S"),
            "metadata": self.metadata,
        }
        atomic_write_text(self.path / MANIFEST, json.dumps(manifest, indent=1) + "\n")


class RolloutLogger(BaseCallback):
    """Records every observation the training env produced and the task reward of each step.

    Attach it to any SB3 algorithm training on a task: ``model.learn(n, callback=RolloutLogger(
    "logs/task_3", task_id=3))``. Observations are raw (below any VecNormalize: taken from
    ``VecNormalize.get_original_obs()``, and terminal observations un-normalised). The reward
    logged is the task reward: ``info[reward_key]`` if given (e.g. the sparse task reward while
    training on a shaped one), else ``info["extrinsic_reward"]`` where a bonus wrapper set it,
    else the env's raw reward; never a bonus. Writes chunks of ``chunk_size`` steps (see the
    format in :mod:`sb3_latent_bonus.data`).

    :param path: the task's log folder.
    :param task_id: the task id to store.
    :param reward_key: info key holding the task reward, if the training reward differs.
    :param chunk_size: steps per chunk (the logger's memory is one chunk).
    :param factors: name -> observation indices (or slice) of each state factor, stored in the
        manifest so that ``inspect-encoder`` can measure what ``z`` encodes without being told.
    :param metadata: extra JSON-serialisable information for the manifest.
    :param record_actions: also log each step's action (as the env received it, after SB3's
        clipping) and each episode's first observation, so that the log is a whole trajectory
        dataset (e.g. for :func:`~sb3_latent_bonus.minari_io.export_minari`). On by default where
        the action space is a Box, Discrete or MultiDiscrete one.
    """

    def __init__(
        self,
        path: str | Path,
        task_id: int | None = None,
        reward_key: str | None = None,
        chunk_size: int = 50_000,
        factors: dict[str, slice | Sequence[int]] | None = None,
        metadata: dict[str, Any] | None = None,
        verbose: int = 0,
        record_actions: bool = True,
    ) -> None:
        super().__init__(verbose)
        self.path = Path(path)
        self.task_id = task_id
        self.reward_key = reward_key
        self.chunk_size = chunk_size
        self.metadata = dict(metadata or {})
        if factors is not None:
            self.metadata["factors"] = {name: _indices(ix) for name, ix in factors.items()}
        self.record_actions = record_actions
        self.writer: RolloutWriter | None = None
        self._vecnorm: VecNormalize | None = None

    def _init_callback(self) -> None:
        assert self.training_env is not None
        venv = self.training_env
        vecnorm = unwrap_vec_wrapper(venv, VecNormalize)
        self._vecnorm = vecnorm if isinstance(vecnorm, VecNormalize) else None
        meta = {"algorithm": type(self.model).__name__, **self.metadata}
        shape = venv.observation_space.shape
        if shape is None:
            raise ValueError(f"RolloutLogger supports array observations only, got {venv.observation_space}")
        recordable = space_to_json(venv.action_space) is not None
        action_space = venv.action_space if self.record_actions and recordable else None
        self.writer = RolloutWriter(self.path, self.task_id, shape, venv.num_envs, self.chunk_size, meta, action_space)

    def _raw(self, obs: np.ndarray) -> np.ndarray:
        return self._vecnorm.unnormalize_obs(obs) if self._vecnorm is not None else obs  # type: ignore[return-value]

    def _on_training_start(self) -> None:
        assert self.writer is not None  # made by _init_callback
        first = None
        if self.writer.action_space is not None:
            last = self._vecnorm.get_original_obs() if self._vecnorm is not None else self.model._last_obs
            if last is None:
                raise RuntimeError("RolloutLogger: the model has no current observation at training start")
            first = np.asarray(last)
        self.writer.start_episodes(obs=first)

    def _on_step(self) -> bool:
        assert self.writer is not None
        infos = self.locals["infos"]
        dones = self.locals["dones"]
        next_obs = self._vecnorm.get_original_obs() if self._vecnorm is not None else self.locals["new_obs"]
        produced = np.array(next_obs, dtype=np.float32, copy=True)
        truncated = np.zeros(len(dones), dtype=bool)
        for i in np.flatnonzero(dones):
            info = infos[i]
            if info.get("terminal_observation") is not None:
                terminal = np.asarray(info["terminal_observation"])
                produced[i] = self._raw(terminal) if self._vecnorm is not None else terminal
            truncated[i] = bool(info.get("TimeLimit.truncated", False))
        rewards = self._task_rewards(infos)
        terminated = np.logical_and(dones, ~truncated)
        if self.writer.action_space is None:
            self.writer.add(produced, rewards, terminated, truncated)
            return True
        actions = self.locals.get("clipped_actions", self.locals.get("actions"))
        self.writer.add(produced, rewards, terminated, truncated, np.asarray(actions), np.asarray(next_obs))
        return True

    def _task_rewards(self, infos: list[dict[str, Any]]) -> np.ndarray:
        if self.reward_key is not None:
            try:
                return np.array([float(info[self.reward_key]) for info in infos], dtype=np.float32)
            except KeyError:
                raise ValueError(
                    f"RolloutLogger(reward_key={self.reward_key!r}): the env's info has no such key"
                ) from None
        if all("extrinsic_reward" in info for info in infos):
            return np.array([float(info["extrinsic_reward"]) for info in infos], dtype=np.float32)
        if self._vecnorm is not None:
            return np.asarray(self._vecnorm.get_original_reward(), dtype=np.float32)
        return np.array(self.locals["rewards"], dtype=np.float32, copy=True)

    def _on_training_end(self) -> None:
        if self.writer is not None:
            self.writer.close()


def _indices(ix: slice | Sequence[int]) -> list[int]:
    if isinstance(ix, slice):
        if ix.stop is None:
            raise ValueError(f"factors: a slice needs an explicit stop, got {ix}")
        return list(range(*ix.indices(ix.stop)))
    return [int(i) for i in ix]


# -------------------------------------------------------------------- reading


def read_manifest(path: str | Path) -> dict[str, Any]:
    """Read and check a task log's manifest.

    :raises FileNotFoundError: no manifest in ``path``.
    :raises FormatError: not one of our logs, or an unknown format version.
    """
    path = Path(path)
    file = path / MANIFEST
    if not file.is_file():
        raise FileNotFoundError(f"{path} is not a rollout log folder (no {MANIFEST})")
    try:
        manifest = json.loads(file.read_text())
    except json.JSONDecodeError as exc:
        raise FormatError(f"{file} is not a rollout log manifest ({exc})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != LOG_FORMAT:
        raise FormatError(f"{file} is not a rollout log manifest of sb3-latent-bonus")
    if manifest.get("format_version") != LOG_FORMAT_VERSION:
        raise FormatError(
            f"{file} has format version {manifest.get('format_version')!r}; this release reads {LOG_FORMAT_VERSION}"
        )
    _check_manifest(manifest, file)
    return manifest


def _check_manifest(manifest: dict[str, Any], file: Path) -> None:
    """Refuse a manifest whose fields are missing, mistyped or disagree with each other."""
    missing = [k for k in ("task_id", "obs_shape", "chunks", "n_steps", "n_rewarded") if k not in manifest]
    if missing:
        raise FormatError(f"{file} lacks {missing}: the manifest is incomplete or hand-edited")
    shape, chunks = manifest["obs_shape"], manifest["chunks"]
    if not (isinstance(shape, list) and shape and all(isinstance(d, int) and d > 0 for d in shape)):
        raise FormatError(f"{file}: obs_shape must be a list of positive ints, got {shape!r}")
    if not isinstance(chunks, list):
        raise FormatError(f"{file}: chunks must be a list, got {type(chunks).__name__}")
    for chunk in chunks:
        ok = isinstance(chunk, dict) and {"file", "n_steps", "n_rewarded"} <= set(chunk)
        name = chunk.get("file") if isinstance(chunk, dict) else None
        if not ok or not isinstance(name, str) or Path(name).name != name or name in ("", ".", ".."):
            raise FormatError(f"{file}: a chunk entry must name a file inside the log folder, got {chunk!r}")
        if not (isinstance(chunk["n_steps"], int) and chunk["n_steps"] >= 0):
            raise FormatError(f"{file}: chunk {name} has n_steps {chunk['n_steps']!r}")
    for total, key in (("n_steps", "n_steps"), ("n_rewarded", "n_rewarded")):
        if manifest[total] != sum(c[key] for c in chunks):
            raise FormatError(
                f"{file}: {total} is {manifest[total]} but its chunks hold {sum(c[key] for c in chunks)}; "
                "the manifest was edited or its chunks changed"
            )


@dataclass(frozen=True)
class TaskLog:
    """One task's steps, loaded: ``obs (n, *shape)`` and ``reward (n,)`` plus episode data."""

    task_id: int | None
    path: Path
    obs: np.ndarray
    reward: np.ndarray
    episode: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    #: the manifest's ``metadata`` (env id, state factors, how it was collected, ...)
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def n_steps(self) -> int:
        return len(self.reward)

    @property
    def rewarded_fraction(self) -> float:
        return float((self.reward > 0).mean()) if len(self.reward) else 0.0

    def __repr__(self) -> str:
        return (
            f"TaskLog(task_id={self.task_id}, n_steps={self.n_steps}, obs_shape={self.obs.shape[1:]}, "
            f"rewarded={self.rewarded_fraction:.2%})"
        )


def load_task_log(path: str | Path) -> TaskLog:
    """Load every chunk the manifest of ``path`` lists."""
    path = Path(path)
    manifest = read_manifest(path)
    parts: dict[str, list[np.ndarray]] = {k: [] for k in ("obs", "reward", "episode", "terminated", "truncated")}
    shape = tuple(manifest["obs_shape"])
    if not manifest.get("complete", False):
        warnings.warn(
            f"{path} is an incomplete log (its logger was stopped before close()): reading its "
            f"{len(manifest['chunks'])} finished chunks, {manifest['n_steps']} steps",
            stacklevel=2,
        )
    for chunk in manifest["chunks"]:
        chunk_file = path / chunk["file"]
        try:
            with np.load(chunk_file, allow_pickle=False) as data:
                arrays = {key: data[key] for key in parts}
        except FileNotFoundError:
            raise FormatError(f"{chunk_file} is listed in the manifest but missing") from None
        except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError) as exc:
            raise FormatError(f"{chunk_file} is not a readable log chunk ({type(exc).__name__}: {exc})") from None
        lengths = {key: len(a) for key, a in arrays.items()}
        if set(lengths.values()) != {chunk["n_steps"]} or arrays["obs"].shape[1:] != shape:
            raise FormatError(
                f"{chunk_file} holds arrays of lengths {lengths} and observations of shape {arrays['obs'].shape[1:]}; "
                f"the manifest says {chunk['n_steps']} steps of shape {shape}"
            )
        for key in parts:
            parts[key].append(arrays[key])
    metadata = dict(manifest.get("metadata") or {})
    if not manifest["chunks"]:
        return TaskLog(
            manifest["task_id"],
            path,
            np.zeros((0, *shape), np.float32),
            np.zeros(0, np.float32),
            np.zeros(0, np.int64),
            np.zeros(0, bool),
            np.zeros(0, bool),
            metadata,
        )
    arrays = {k: np.concatenate(v) for k, v in parts.items()}
    return TaskLog(manifest["task_id"], path, metadata=metadata, **arrays)


def task_log_folders(path: str | Path) -> list[Path]:
    """``path`` itself if it is a task log folder, else the task log folders inside it.

    :raises FileNotFoundError: if there is none.
    """
    root = Path(path)
    folders = [root] if (root / MANIFEST).exists() else sorted(p.parent for p in root.glob(f"*/{MANIFEST}"))
    if not folders:
        raise FileNotFoundError(f"no rollout logs in {root}")
    return folders


def oversample_indices(
    indices: np.ndarray, rewarded: np.ndarray, batch_size: int, rewarded_fraction: float, rng: np.random.Generator
) -> np.ndarray:
    """Draw ``batch_size`` of ``indices`` with replacement, ``round(batch_size *
    rewarded_fraction)`` of them among those whose ``rewarded`` flag is set (all uniformly if
    none is): the one oversampling rule of the package.

    :param indices: the step indices to draw from.
    :param rewarded: one flag per entry of ``indices``.

    >>> oversample_indices(np.arange(4), np.array([0, 0, 0, 1], bool), 4, 0.5, np.random.default_rng(0))[2:]
    array([3, 3])
    """
    n_pos = round(batch_size * rewarded_fraction)
    positive = indices[rewarded]
    if n_pos == 0 or len(positive) == 0:
        return rng.choice(indices, size=batch_size)
    return np.concatenate([rng.choice(indices, size=batch_size - n_pos), rng.choice(positive, size=n_pos)])


class PriorTaskDataset:
    """The logs of one or many prior tasks, for training the reward encoder.

    :param paths: task log folders (each written by :class:`RolloutLogger` or
        :class:`RolloutWriter`), or one folder holding such folders.
    :param require_rewards: a task with no rewarded step raises (``True``, default) or only
        warns (``False``): its head would learn that reward is always 0.
    """

    def __init__(self, paths: str | Path | Sequence[str | Path], require_rewards: bool = True) -> None:
        if isinstance(paths, (str, Path)):
            paths = task_log_folders(paths)
        if len(paths) == 0:
            raise ValueError("PriorTaskDataset needs at least one task log folder, got none")
        self.tasks: list[TaskLog] = [load_task_log(p) for p in paths]
        self._check(require_rewards)

    @classmethod
    def from_minari(
        cls,
        datasets: Any,
        task_ids: Sequence[int | None] | None = None,
        reward_key: str | None = None,
        require_rewards: bool = True,
    ) -> PriorTaskDataset:
        """The prior tasks from Minari datasets, one dataset per task (needs the ``minari``
        extra; nothing is downloaded). The mapping is in :mod:`sb3_latent_bonus.minari_io`.

        :param datasets: :class:`minari.MinariDataset` objects, local dataset ids or dataset
            folders (or one of them).
        :param task_ids: one id per dataset; by default each dataset's metadata ``task_id``
            (written by ``export-minari``), else ``None``.
        :param reward_key: read the task reward from ``infos[reward_key]`` instead of
            ``rewards`` (datasets recorded while training on a shaped reward).
        :param require_rewards: as for the constructor.
        """
        from sb3_latent_bonus.minari_io import minari_task_logs

        if isinstance(datasets, (str, Path)) or not isinstance(datasets, Sequence):
            datasets = [datasets]
        if len(datasets) == 0:
            raise ValueError("PriorTaskDataset.from_minari needs at least one dataset, got none")
        dataset = cls.__new__(cls)
        dataset.tasks = minari_task_logs(datasets, task_ids, reward_key)
        dataset._check(require_rewards)
        return dataset

    def _check(self, require_rewards: bool) -> None:
        first = self.tasks[0]
        for t in self.tasks[1:]:
            if t.obs.shape[1:] != first.obs.shape[1:]:
                raise ValueError(
                    f"task logs have different observation shapes: {t.path} (task {t.task_id}) has "
                    f"{t.obs.shape[1:]}, {first.path} (task {first.task_id}) has {first.obs.shape[1:]}"
                )
        for t in self.tasks:
            if t.n_steps == 0:
                raise ValueError(f"task log {t.path} (task {t.task_id}) is empty")
            if not (t.reward > 0).any():
                message = (
                    f"task log {t.path} (task {t.task_id}) has no rewarded step: its head can only learn "
                    "'reward is always 0'; train the prior task longer or use a shaped training reward"
                )
                if require_rewards:
                    raise ValueError(message)
                import warnings

                warnings.warn(message, stacklevel=2)

    @property
    def n_tasks(self) -> int:
        return len(self.tasks)

    @property
    def obs_shape(self) -> tuple[int, ...]:
        return tuple(self.tasks[0].obs.shape[1:])

    @property
    def task_ids(self) -> list[int | None]:
        return [t.task_id for t in self.tasks]

    @property
    def metadata(self) -> dict[str, Any]:
        """The first task's manifest metadata (env id, factors, how the logs were made)."""
        return self.tasks[0].metadata

    @property
    def factors(self) -> dict[str, list[int]] | None:
        """Name -> observation indices of each state factor, if the logs name them
        (``metadata["factors"]``, written by the pusher's ``collect`` or ``RolloutLogger(factors=...)``)."""
        factors = self.metadata.get("factors")
        return None if factors is None else {str(k): [int(i) for i in v] for k, v in factors.items()}

    def sample(
        self, batch_size: int, task: int, rng: np.random.Generator | None = None, rewarded_fraction: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """A batch ``(obs, reward)`` of task number ``task`` (0-based position, not id).

        :param rewarded_fraction: this fraction of the batch is drawn from the task's rewarded
            steps (oversampling against the sparse-reward imbalance; see
            :func:`oversample_indices`).
        """
        log = self.tasks[task]
        idx = oversample_indices(
            np.arange(log.n_steps), log.reward > 0, batch_size, rewarded_fraction, rng or np.random.default_rng()
        )
        return log.obs[idx], log.reward[idx]

    def __repr__(self) -> str:
        steps = [t.n_steps for t in self.tasks]
        rewarded = [t.rewarded_fraction for t in self.tasks]
        return (
            f"PriorTaskDataset(n_tasks={self.n_tasks}, obs_shape={self.obs_shape}, steps={sum(steps)} "
            f"({min(steps)}-{max(steps)} per task), rewarded={min(rewarded):.1%}-{max(rewarded):.1%})"
        )
