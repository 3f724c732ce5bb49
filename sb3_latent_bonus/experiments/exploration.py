"""The paper's Appendix C: pure-exploration policies and the trajectories they produce.

Each policy is trained on the bonus alone (``pure_exploration=True``: the task reward is
dropped) with the VAE over a different feature map: ``o_0`` (oracle), ``z`` (the learned
encoder) and the full state. Then 100 episodes of each trained policy are rolled out and the
trajectories of the pusher and of the object of interest are plotted, as in the paper's
Figs. 5 and 6: a policy that explores what matters moves the object; one that explores the whole
state mostly moves the pusher. Whether one policy ever finds the object varies from seed to
seed, so :func:`run_exploration` trains one per method, task and seed and reports the means.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sb3_latent_bonus.experiments.methods import get_method
from sb3_latent_bonus.serialization import atomic_write_text

#: how the figure names each state-bonus method's feature map
FEATURES = {"oracle": "o_0", "latent": "z", "full": "full state"}
COLORS = {"oracle": "tab:green", "latent": "tab:purple", "full": "tab:blue"}


def train_explorer(
    method: str,
    task_id: int,
    total_steps: int,
    encoder: str | None = None,
    beta: float = 1.0,
    seed: int = 0,
    n_envs: int = 8,
    n_steps: int = 256,
) -> Any:
    """Train TRPO (the runs' :class:`~sb3_latent_bonus.experiments.algorithms.FastTRPO` with
    their defaults) on the bonus alone for one feature map; returns the model."""
    import torch

    from sb3_latent_bonus.envs.vector import make_pusher_vec_env
    from sb3_latent_bonus.experiments.run import make_model
    from sb3_latent_bonus.numpy_nn import single_blas_thread

    row = get_method(method)
    if not row.state_bonus:
        raise ValueError(f"method must be a state-bonus method, one of {sorted(FEATURES)}, got {method!r}")
    torch.set_num_threads(1)
    venv = make_pusher_vec_env(n_envs=n_envs, seed=seed, env_kwargs={"task_id": task_id})
    setup = row.apply(venv, venv.get_attr("layout", [0])[0], encoder=encoder, beta=beta, pure_exploration=True)
    model = make_model("trpo", setup.venv, n_steps, seed, setup.algo_kwargs)
    with single_blas_thread():
        model.learn(total_steps, callback=setup.callbacks)
    return model


def rollout_trajectories(model: Any, task_id: int, episodes: int = 100, seed: int = 0) -> dict[str, np.ndarray]:
    """Positions of the pusher and of ``o_0`` over ``episodes`` stochastic episodes:
    arrays ``(episodes, steps + 1, 2)``."""
    from sb3_latent_bonus.envs.object_pusher import ObjectPusherEnv

    env = ObjectPusherEnv(task_id=task_id)
    layout = env.layout
    pusher, obj = [], []
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        p, o = [obs[layout.pusher].copy()], [obs[layout.interest].copy()]
        for _ in range(100):
            action, _ = model.predict(obs, deterministic=False)
            obs, *_ = env.step(action)
            p.append(obs[layout.pusher].copy())
            o.append(obs[layout.interest].copy())
        pusher.append(p)
        obj.append(o)
    return {"pusher": np.asarray(pusher), "object": np.asarray(obj)}


def episode_frames(model: Any, task_id: int, seed: int = 0, size: int = 160) -> list[np.ndarray]:
    """The rendered frames of one stochastic episode of ``model`` on the task."""
    from sb3_latent_bonus.envs.object_pusher import ObjectPusherEnv

    env = ObjectPusherEnv(task_id=task_id, render_mode="rgb_array", render_size=size)
    obs, _ = env.reset(seed=seed)
    frames = [env.render()]
    for _ in range(100):
        action, _ = model.predict(obs, deterministic=False)
        obs, *_ = env.step(action)
        frames.append(env.render())
    return [f for f in frames if f is not None]


def save_side_by_side_gif(films: dict[str, list[np.ndarray]], path: str | Path, fps: int = 25) -> Path:
    """An animated GIF of several episodes played side by side, each titled with its key."""
    from PIL import Image, ImageDraw

    names = list(films)
    length = max(len(f) for f in films.values())
    frames = []
    for t in range(length):
        tiles = []
        for name in names:
            tile = Image.fromarray(films[name][min(t, len(films[name]) - 1)])
            ImageDraw.Draw(tile).text((4, 2), f"bonus over {FEATURES.get(name, name)}", fill=(0, 0, 0))
            tiles.append(np.asarray(tile))
        frames.append(Image.fromarray(np.concatenate(tiles, axis=1)))
    path = Path(path)
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=round(1000 / fps), loop=0)
    return path


def _draw_trajectories(axes: Any, trajectories: dict[str, dict[str, np.ndarray]], task_id: int) -> None:
    from sb3_latent_bonus.envs.tasks import sample_task
    from sb3_latent_bonus.plotting import pyplot

    plt = pyplot()
    ox, oy = sample_task(task_id).objects[0]  # the default object of interest
    for col, m in enumerate(trajectories):
        for row, key in enumerate(("pusher", "object")):
            ax = axes[row][col]
            for traj in trajectories[m][key]:
                if key == "object" and np.abs(traj[-1] - traj[0]).max() < 1e-3:
                    continue  # the object was not moved in this episode
                ax.plot(traj[:, 0], traj[:, 1], color=COLORS[m], alpha=0.25, lw=0.8)
            ax.add_patch(plt.Rectangle((ox - 0.04, oy - 0.04), 0.08, 0.08, color="red", zorder=3))
            ax.set_xlim(-1, 1)
            ax.set_ylim(-1, 1)
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(f"{key}: bonus over {FEATURES[m]}", fontsize=9)


def plot_trajectories(
    trajectories: dict[str, dict[str, np.ndarray]],
    task_id: int,
    path: str | Path,
    moved: dict[str, list[float]] | None = None,
    title: str | None = None,
) -> Path:
    """Pusher trajectories (top row) and object trajectories (second row) per method on
    ``task_id``, with ``o_0``'s start as a red square.

    :param moved: per method, the fraction of episodes in which each of its policies moved the
        object; when given, a bottom row shows them as one dot per policy, with their mean.
    :param title: the figure's title (default: one naming the task and the trajectory count).
    """
    from sb3_latent_bonus.plotting import pyplot, save_figure

    plt = pyplot()
    methods = list(trajectories)
    rows = 2 if moved is None else 3
    fig = plt.figure(figsize=(3.2 * len(methods), 3.2 * rows), dpi=120)
    grid = fig.add_gridspec(rows, len(methods), height_ratios=[1, 1, 0.7][:rows])
    axes = [[fig.add_subplot(grid[r, c]) for c in range(len(methods))] for r in range(2)]
    _draw_trajectories(axes, trajectories, task_id)
    if moved is not None:
        ax = fig.add_subplot(grid[2, :])
        jitter = np.random.default_rng(0)
        for i, m in enumerate(moved):
            values = np.asarray(moved[m], dtype=float)
            x = i + jitter.uniform(-0.12, 0.12, len(values))
            ax.scatter(x, values, color=COLORS.get(m, "black"), alpha=0.8, s=18, zorder=3)
            ax.hlines(values.mean(), i - 0.3, i + 0.3, color=COLORS.get(m, "black"), lw=2.5)
            ax.text(i + 0.33, values.mean(), f"mean {values.mean():.0%}", va="center", fontsize=8)
        ax.set_xticks(range(len(moved)), [f"bonus over {FEATURES.get(m, m)}" for m in moved], fontsize=9)
        ax.set_xlim(-0.5, len(moved) - 0.3)
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel("object moved\n(fraction of episodes)", fontsize=8)
        ax.grid(axis="y", alpha=0.3)
        ax.set_title("every policy (task x seed): one dot each, bar at the mean", fontsize=9)
    n = len(next(iter(trajectories.values()))["pusher"]) if trajectories else 0
    fig.suptitle(
        title or f"pure exploration, task {task_id}: {n} trajectories per policy (red: o_0 at the start)", fontsize=10
    )
    fig.tight_layout()
    return save_figure(fig, path)


def _summarise(traj: dict[str, np.ndarray]) -> dict[str, float]:
    start, end = traj["object"][:, 0], traj["object"][:, -1]
    moved = np.abs(end - start).max(axis=1) > 1e-3
    return {
        "object_moved_fraction": float(moved.mean()),
        "mean_object_displacement": float(np.linalg.norm(end - start, axis=1).mean()),
        "mean_pusher_path_length": float(np.linalg.norm(np.diff(traj["pusher"], axis=1), axis=2).sum(1).mean()),
    }


def explore_policy(
    method: str,
    task_id: int,
    total_steps: int,
    encoder: str | None,
    seed: int,
    episodes: int,
    frames: bool = False,
) -> dict[str, Any]:
    """One pure explorer: train it (:func:`train_explorer`), roll out ``episodes`` episodes
    (:func:`rollout_trajectories`) and summarise them. A module-level function, so that
    :func:`~sb3_latent_bonus.backends.run_jobs` can run several at once.

    :return: ``method``, ``task_id``, ``seed``, the three summary figures (see
        :func:`run_exploration`), ``seconds``, ``trajectories`` and ``frames`` (one episode's
        rendered frames when ``frames`` is true, else ``None``).
    """
    t0 = time.perf_counter()
    model = train_explorer(method, task_id, total_steps, encoder=encoder, seed=seed)
    film = episode_frames(model, task_id, seed) if frames else None
    traj = rollout_trajectories(model, task_id, episodes, seed)
    return {
        "method": method,
        "task_id": task_id,
        "seed": seed,
        **_summarise(traj),
        "seconds": time.perf_counter() - t0,
        "trajectories": traj,
        "frames": film,
    }


def run_exploration(
    out_dir: str | Path,
    tasks: int | Sequence[int],
    total_steps: int,
    encoder: str | None = None,
    methods: tuple[str, ...] = ("oracle", "latent", "full"),
    episodes: int = 100,
    seed: int = 0,
    gif: bool = False,
    seeds: int = 1,
    n_jobs: int | None = 1,
) -> dict[str, Any]:
    """Train one pure explorer per method, task and seed, roll each out, and write
    ``exploration.png`` and ``exploration.json``.

    Whether a pure explorer ever finds the object is close to a coin flip per seed, so one
    policy decides little: pass several ``tasks`` and ``seeds`` and read the mean.

    :param tasks: one new-task id or several.
    :param seeds: policies per method and task, with seeds ``seed, seed + 1, ...``.
    :param n_jobs: policies trained at once (``None``: one per CPU).
    :param gif: also write ``exploration.gif``: one episode of each method's first policy (the
        first task, ``seed``), side by side.
    :return: what ``exploration.json`` holds: per method, the mean over its policies of the
        fraction of episodes in which the object of interest moved, of the object's displacement
        and of the pusher's path length; ``policies_moving_object``, how many of its
        ``n_policies`` moved the object in at least half their episodes; and ``policies``, each
        policy's figures with its task and seed. The figure draws the first task's trajectories
        (``episodes // seeds`` of each of its policies) and every policy's fraction.
    """
    from sb3_latent_bonus.backends import run_jobs

    if seeds < 1:
        raise ValueError(f"seeds must be >= 1, got {seeds}")
    task_ids = [int(tasks)] if isinstance(tasks, int | np.integer) else [int(t) for t in tasks]
    if not task_ids:
        raise ValueError("tasks must name at least one task id")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    used = [m for m in methods if not (m == "latent" and encoder is None)]
    jobs = [
        (m, task, total_steps, encoder, s, episodes, gif and task == task_ids[0] and s == seed)
        for task in task_ids
        for s in range(seed, seed + seeds)
        for m in used
    ]
    results = run_jobs(explore_policy, jobs, n_jobs=n_jobs)
    summary: dict[str, Any] = {}
    shown: dict[str, dict[str, np.ndarray]] = {}
    films: dict[str, list[np.ndarray]] = {}
    per_seed = max(1, episodes // seeds)
    for m in used:
        mine = [r for r in results if r["method"] == m]
        keys = ("object_moved_fraction", "mean_object_displacement", "mean_pusher_path_length")
        summary[m] = {
            **{k: float(np.mean([r[k] for r in mine])) for k in keys},
            "policies_moving_object": sum(r["object_moved_fraction"] >= 0.5 for r in mine),
            "n_policies": len(mine),
            "policies": [{k: r[k] for k in ("task_id", "seed", *keys, "seconds")} for r in mine],
        }
        first = [r["trajectories"] for r in mine if r["task_id"] == task_ids[0]]
        shown[m] = {key: np.concatenate([t[key][:per_seed] for t in first]) for key in ("pusher", "object")}
        for r in mine:
            if r["frames"] is not None:
                films[m] = r["frames"]
    moved = {m: [p["object_moved_fraction"] for p in summary[m]["policies"]] for m in used}
    title = (
        f"pure exploration, {total_steps:,} steps per policy; on task {task_ids[0]}, {min(per_seed, episodes)} "
        f"episodes of each of its {seeds} {'policies' if seeds > 1 else 'policy'} per method (red: o_0 at the start)"
    )
    png = plot_trajectories(
        shown, task_ids[0], out / "exploration.png", moved=moved if seeds * len(task_ids) > 1 else None, title=title
    )
    animation = save_side_by_side_gif(films, out / "exploration.gif") if gif else None
    result = {
        "task_id": task_ids[0],
        "tasks": task_ids,
        "seeds": list(range(seed, seed + seeds)),
        "total_steps": total_steps,
        "episodes": episodes,
        "methods": summary,
        "seconds": time.perf_counter() - t0,
        "figure": str(png),
        "animation": None if animation is None else str(animation),
    }
    atomic_write_text(out / "exploration.json", json.dumps(result, indent=1) + "\n")
    return result
