"""Statistics and pictures of a policy on the object-pusher family (random policy by default)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from sb3_latent_bonus.envs.object_pusher import ObjectPusherEnv

Policy = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class PolicyStats:
    """What a policy achieved over ``episodes`` episodes on each of ``tasks``.

    :param tasks: the task ids.
    :param episodes: number of episodes in all.
    :param moved_fraction: fraction of episodes in which the object of interest moved (> 1e-3).
    :param success_fraction: fraction of episodes with at least one rewarded step.
    :param rewarded_step_fraction: fraction of all steps that got a reward.
    :param mean_return: mean episode return (task reward).
    :param mean_final_distance: mean distance between object of interest and goal at episode end.
    """

    tasks: tuple[int, ...]
    episodes: int
    moved_fraction: float
    success_fraction: float
    rewarded_step_fraction: float
    mean_return: float
    mean_final_distance: float

    def to_dict(self) -> dict[str, object]:
        """A JSON-ready dict."""
        d = asdict(self)
        d["tasks"] = list(self.tasks)
        return d


def policy_stats(
    tasks: Sequence[int],
    episodes_per_task: int = 100,
    max_episode_steps: int = 100,
    policy: Policy | None = None,
    seed: int = 0,
    **env_kwargs: object,
) -> PolicyStats:
    """Run ``policy`` (uniform random actions if ``None``) on each task and summarise.

    :param tasks: task ids of the family.
    :param episodes_per_task: episodes on each task.
    :param max_episode_steps: steps per episode.
    :param policy: maps an observation to an action.
    :param seed: seeds the env and the random actions.
    :param env_kwargs: passed to :class:`ObjectPusherEnv`.
    """
    if episodes_per_task < 1 or max_episode_steps < 1:
        raise ValueError("episodes_per_task and max_episode_steps must be >= 1")
    rng = np.random.default_rng(seed)
    moved = success = rewarded = steps = 0
    returns: list[float] = []
    final: list[float] = []
    for t, task_id in enumerate(tasks):
        env = ObjectPusherEnv(task_id=task_id, **env_kwargs)  # type: ignore[arg-type]
        interest = env.layout.interest
        for ep in range(episodes_per_task):
            obs, info = env.reset(seed=seed + 7919 * t + ep)
            start = obs[interest].copy()
            ret, hit = 0.0, False
            for _ in range(max_episode_steps):
                action = rng.uniform(-1, 1, size=2) if policy is None else policy(obs)
                obs, r, _, _, info = env.step(action)
                reward = float(r)
                ret += reward
                rewarded += reward > 0
                hit = hit or reward > 0
                steps += 1
            moved += bool(np.linalg.norm(obs[interest] - start) > 1e-3)
            success += hit
            returns.append(ret)
            final.append(float(info["distance"]))
        env.close()
    n = len(returns)
    return PolicyStats(
        tasks=tuple(tasks),
        episodes=n,
        moved_fraction=moved / n,
        success_fraction=success / n,
        rewarded_step_fraction=rewarded / steps,
        mean_return=float(np.mean(returns)),
        mean_final_distance=float(np.mean(final)),
    )


def save_filmstrip(
    path: str | Path,
    task_id: int = 0,
    n_frames: int = 8,
    every: int = 12,
    seed: int = 0,
    policy: Policy | None = None,
    **env_kwargs: object,
) -> Path:
    """Render ``n_frames`` frames of one episode (every ``every`` steps) side by side to a PNG."""
    from PIL import Image

    rng = np.random.default_rng(seed)
    env = ObjectPusherEnv(task_id=task_id, render_mode="rgb_array", **env_kwargs)  # type: ignore[arg-type]
    obs, _ = env.reset(seed=seed)
    frames = []
    for i in range(n_frames * every):
        if i % every == 0:
            frame = env.render()
            if frame is not None:
                frames.append(frame)
        action = rng.uniform(-1, 1, size=2) if policy is None else policy(obs)
        obs, *_ = env.step(action)
    env.close()
    strip = np.concatenate([np.pad(f, ((4, 4), (4, 4), (0, 0)), constant_values=255) for f in frames], axis=1)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(strip).save(out)
    return out


def env_demo(out_dir: str | Path, n_tasks: int = 10, episodes: int = 100, seed: int = 0) -> dict[str, object]:
    """Filmstrips of a random and a scripted episode and the statistics of both policies on
    ``n_tasks`` prior tasks; writes ``random_policy.png``, ``scripted_policy.png`` and
    ``policy_stats.json`` into ``out_dir`` and returns the statistics and paths."""
    import json

    from sb3_latent_bonus.envs.scripted import ScriptedPusher
    from sb3_latent_bonus.envs.tasks import task_split

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tasks = task_split(n_tasks, 0).prior
    random_png = save_filmstrip(out / "random_policy.png", task_id=tasks[0], seed=seed)
    scripted_png = save_filmstrip(
        out / "scripted_policy.png", task_id=tasks[0], seed=seed, policy=ScriptedPusher(noise=0.1, seed=seed)
    )
    stats = policy_stats(tasks, episodes_per_task=episodes, seed=seed)
    scripted = policy_stats(
        tasks, episodes_per_task=max(1, episodes // 10), seed=seed, policy=ScriptedPusher(seed=seed)
    )
    table = out / "policy_stats.json"
    table.write_text(
        json.dumps({"random_policy": stats.to_dict(), "scripted_policy": scripted.to_dict()}, indent=2) + "\n"
    )
    return {"random": stats, "scripted": scripted, "frames": [random_png, scripted_png], "table": table}
