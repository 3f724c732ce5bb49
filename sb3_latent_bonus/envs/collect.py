"""Collect prior-task logs on the pusher family: solve each prior task, log what was visited.

The paper assumes the prior tasks were solved and their training logs kept. Two documented ways
to get them here:

- ``method="scripted"`` (default): a noisy scripted pushing controller
  (:class:`~sb3_latent_bonus.envs.scripted.ScriptedPusher`, noise drawn per episode), logged
  with :class:`~sb3_latent_bonus.data.RolloutWriter`: a few seconds per 100k-step task, 6-10%
  of the steps rewarded.
- ``method="ppo"`` (the paper's premise: logs of real training runs): train SB3 PPO on each
  prior task with a dense shaping reward, ``-(d(pusher, o) + d(o, goal))`` scaled by
  ``shaping_scale``, added to the sparse task reward;
  :class:`~sb3_latent_bonus.data.RolloutLogger` logs every visited state with the *sparse task
  reward* (``info["task_reward"]``) as the regression target. It is not the default: see the
  docs page "Prior-task logs" for how often PPO solves the prior tasks that way.

Every log's manifest names the pusher's state factors (``metadata["factors"]``), the object of
interest and the agent, so ``inspect-encoder`` reads them from the data.

Both vary the layout of the other objects every episode by default (``randomize_distractors``):
with a fixed layout per task the encoder learns the layout as a task label.
"""

from __future__ import annotations

import json
import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from sb3_latent_bonus.backends import run_jobs
from sb3_latent_bonus.data import RolloutWriter, is_writer_file, load_task_log, read_manifest
from sb3_latent_bonus.envs.object_pusher import ObjectPusherEnv
from sb3_latent_bonus.envs.scripted import scripted_rollout
from sb3_latent_bonus.envs.tasks import PusherLayout
from sb3_latent_bonus.serialization import atomic_write_text

COLLECT_METHODS = ("ppo", "scripted")


class DenseShapingWrapper(gym.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray]):
    """Adds ``-scale * (d(pusher, o) + d(o, goal))`` to the pusher's sparse reward.

    The task reward stays in ``info["task_reward"]`` (what the logs record). Only for solving
    prior tasks; the method itself never sees a shaped reward.

    :param env: an :class:`ObjectPusherEnv` (possibly wrapped).
    :param scale: weight of the shaping term.
    """

    def __init__(self, env: gym.Env, scale: float = 0.1) -> None:
        super().__init__(env)
        base = env.unwrapped
        if not isinstance(base, ObjectPusherEnv):
            raise ValueError(f"DenseShapingWrapper needs an ObjectPusherEnv, got {type(base).__name__}")
        layout = base.layout
        self._o, self._p, self._g = layout.interest, layout.pusher, layout.goal
        self.scale = scale

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        o, p, g = obs[self._o], obs[self._p], obs[self._g]
        shaping = -self.scale * (float(np.linalg.norm(p - o)) + float(np.linalg.norm(o - g)))
        info["task_reward"] = float(reward)
        return obs, float(reward) + shaping, terminated, truncated, info


@dataclass(frozen=True)
class CollectResult:
    """What collecting one prior task gave."""

    task_id: int
    path: str
    n_steps: int
    rewarded_fraction: float
    seconds: float


def _env_kwargs(task_id: int, randomize_distractors: bool, env_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    return {"task_id": task_id, "randomize_distractors": randomize_distractors, **(env_kwargs or {})}


def pusher_log_metadata(layout: PusherLayout, **extra: Any) -> dict[str, Any]:
    """What a pusher log's manifest says about its data: the env id, the state factors (name ->
    observation indices), the object of interest and the agent, plus ``extra``."""
    from sb3_latent_bonus import ENV_ID

    return {
        "env_id": ENV_ID,
        "factors": layout.factor_indices(),
        "interest_factor": f"o_{layout.object_of_interest}",
        "agent_factor": "pusher",
        "static_factors": ["goal"],
        **extra,
    }


def collect_task_scripted(
    path: str | Path,
    task_id: int,
    steps: int = 100_000,
    noise: float = 0.5,
    randomize_distractors: bool = True,
    max_episode_steps: int = 100,
    seed: int = 0,
    env_kwargs: dict[str, Any] | None = None,
    chunk_size: int = 50_000,
    resume: bool = False,
) -> CollectResult:
    """Log ``steps`` steps of a noisy scripted pushing controller on one task.

    The noise is drawn anew per episode in ``[0, noise]``, so some episodes push well and
    others wander: the logs hold both rewarded and unrewarded states.

    :param chunk_size: steps per chunk file.
    :param resume: continue an incomplete log in ``path`` after its last complete chunk (the
        result equals an uninterrupted collection) instead of starting one.
    """
    t0 = time.perf_counter()
    kwargs = _env_kwargs(task_id, randomize_distractors, env_kwargs)
    env = ObjectPusherEnv(**kwargs)
    metadata = pusher_log_metadata(
        env.layout, method="scripted", noise=noise, env_kwargs=kwargs, requested_steps=steps, seed=seed
    )
    done = 0
    has_log = resume and (Path(path) / "manifest.json").exists()
    if has_log and read_manifest(path).get("metadata") != json.loads(json.dumps(metadata)):
        _clear_interrupted_log(Path(path))  # our own log of other settings: start over
    if resume and (Path(path) / "manifest.json").exists():
        writer = RolloutWriter.resume(path, chunk_size=chunk_size)
        done = writer.total_steps
    else:
        shape = env.observation_space.shape
        writer = RolloutWriter(path, task_id, shape, 1, chunk_size, metadata, env.action_space)  # type: ignore[arg-type]
    if done == 0 and writer.awaiting_start:
        first, _ = env.reset(seed=seed)  # what scripted_rollout's own reset returns
        writer.start_episodes(obs=first[None])
    # The scripted rollout is deterministic: a resumed log replays the steps already written
    # without writing them, then continues exactly as an uninterrupted collection would.
    for k, step in enumerate(scripted_rollout(env, steps, noise, seed, max_episode_steps)):
        if k == done - 1 and writer.awaiting_start:  # resumed where an episode had just ended
            writer.start_episodes(obs=step.next_obs[None])
        if k >= done:
            writer.add(
                step.obs[None],
                np.array([step.reward]),
                np.array([step.terminated]),
                np.array([step.truncated]),
                step.action[None],
                step.next_obs[None],
            )
    writer.close()
    log = load_task_log(path)
    return CollectResult(task_id, str(path), log.n_steps, log.rewarded_fraction, time.perf_counter() - t0)


def collect_task_ppo(
    path: str | Path,
    task_id: int,
    steps: int = 120_000,
    n_envs: int = 8,
    shaping_scale: float = 0.1,
    randomize_distractors: bool = True,
    seed: int = 0,
    env_kwargs: dict[str, Any] | None = None,
) -> CollectResult:
    """Train PPO on one task with a dense shaping reward; log every visited state with the
    sparse task reward."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from sb3_latent_bonus import ENV_ID
    from sb3_latent_bonus.data import RolloutLogger

    torch.set_num_threads(1)
    t0 = time.perf_counter()
    kwargs = _env_kwargs(task_id, randomize_distractors, env_kwargs)
    venv = make_vec_env(
        ENV_ID,
        n_envs=n_envs,
        seed=seed,
        env_kwargs=kwargs,
        wrapper_class=DenseShapingWrapper,
        wrapper_kwargs={"scale": shaping_scale},
    )
    model = PPO("MlpPolicy", venv, n_steps=256, batch_size=256, seed=seed, device="cpu")
    layout = ObjectPusherEnv(**kwargs).layout
    logger = RolloutLogger(
        path,
        task_id,
        reward_key="task_reward",
        metadata=pusher_log_metadata(
            layout, method="ppo", shaping_scale=shaping_scale, env_kwargs=kwargs, requested_steps=steps
        ),
    )
    model.learn(steps, callback=logger)
    venv.close()
    log = load_task_log(path)
    return CollectResult(task_id, str(path), log.n_steps, log.rewarded_fraction, time.perf_counter() - t0)


def _collect_one(method: str, path: str, task_id: int, steps: int, seed: int, kwargs: dict[str, Any]) -> CollectResult:
    if method == "scripted":
        return collect_task_scripted(path, task_id, steps, seed=seed, **kwargs)
    return collect_task_ppo(path, task_id, steps, seed=seed, **kwargs)


def _resumable(path: Path) -> bool:
    """True if ``path`` holds an incomplete scripted log whose manifest and chunks read."""
    try:
        manifest = read_manifest(path)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "incomplete log": that is what is being checked
            load_task_log(path)
    except (ValueError, OSError):
        return False
    return not manifest.get("complete") and (manifest.get("metadata") or {}).get("method") == "scripted"


def _clear_interrupted_log(path: Path) -> None:
    """Delete what a killed logger left in ``path`` (its manifest, chunks and temporary files),
    refusing if the folder holds anything else: never delete what the package did not write."""
    ours = [f for f in path.iterdir() if is_writer_file(f.name)]
    foreign = sorted(f.name for f in path.iterdir() if f not in ours)
    if foreign:
        raise ValueError(
            f"{path} holds files this package did not write ({', '.join(foreign[:3])}"
            f"{', ...' if len(foreign) > 3 else ''}) and no complete log; move them or use another --out"
        )
    for f in ours:
        f.unlink()


def collect_prior_tasks(
    out_dir: str | Path,
    task_ids: Sequence[int],
    steps_per_task: int | None = None,
    method: str = "scripted",
    n_jobs: int | None = None,
    seed: int = 0,
    progress: Callable[[CollectResult], None] | None = None,
    **method_kwargs: Any,
) -> list[CollectResult]:
    """Collect the logs of ``task_ids`` into ``out_dir/task_<id>``, in parallel processes.

    A task whose log is already complete is not collected again (resumable).

    :param out_dir: the dataset folder (read it back with ``PriorTaskDataset(out_dir)``).
    :param task_ids: prior-task ids (e.g. ``task_split(10, 0).prior``).
    :param steps_per_task: steps to log per task (default 120k for ``"ppo"``, 100k for ``"scripted"``).
    :param method: ``"ppo"`` or ``"scripted"`` (see the module docs).
    :param n_jobs: worker processes (default: the CPU count).
    :param seed: base seed; task ``k`` uses ``seed + k``.
    :param progress: called with each finished task's result.
    :param method_kwargs: passed to :func:`collect_task_ppo` or :func:`collect_task_scripted`.
    """
    if method not in COLLECT_METHODS:
        raise ValueError(f"method must be one of {COLLECT_METHODS}, got {method!r}")
    if not task_ids:
        raise ValueError("task_ids is empty: pass at least one prior-task id")
    steps = steps_per_task or (120_000 if method == "ppo" else 100_000)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results: list[CollectResult] = []
    todo = []
    for i, task_id in enumerate(task_ids):
        path = out / f"task_{task_id}"
        manifest = path / "manifest.json"
        if manifest.exists() and json.loads(manifest.read_text()).get("complete"):
            log = load_task_log(path)
            asked = log.metadata.get("requested_steps")  # logs before 0.3 do not say: compare the steps
            if (asked is not None and asked != steps) or (asked is None and log.n_steps < steps):
                raise ValueError(
                    f"{path} holds a complete log collected for {asked or log.n_steps} steps, not the {steps} "
                    "asked for; use another --out (or --steps), or delete that folder to collect it again"
                )
            result = CollectResult(task_id, str(path), log.n_steps, log.rewarded_fraction, 0.0)
            results.append(result)
            if progress:
                progress(result)
            continue
        kwargs = dict(method_kwargs)
        if path.exists():
            if method == "scripted" and manifest.exists() and _resumable(path):
                kwargs["resume"] = True  # continue after the last complete chunk
            else:
                _clear_interrupted_log(path)
        todo.append((method, str(path), task_id, steps, seed + i, kwargs))

    def done(result: CollectResult) -> None:
        results.append(result)
        if progress:
            progress(result)

    run_jobs(_collect_one, todo, n_jobs=n_jobs, on_result=done)
    order = {t: i for i, t in enumerate(task_ids)}
    results.sort(key=lambda r: order[r.task_id])
    summary = {
        "method": method,
        "steps_per_task": steps,
        "tasks": [r.__dict__ for r in results],
        "mean_rewarded_fraction": float(np.mean([r.rewarded_fraction for r in results])),
    }
    atomic_write_text(out / "collect_summary.json", json.dumps(summary, indent=1) + "\n")
    if any(r.rewarded_fraction == 0 or math.isnan(r.rewarded_fraction) for r in results):
        warnings.warn("some prior tasks logged no rewarded step; train them longer", stacklevel=2)
    return results
