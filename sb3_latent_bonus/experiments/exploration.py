"""The paper's Appendix C: pure-exploration policies and the trajectories they produce.

Each policy is trained on the bonus alone (``pure_exploration=True``: the task reward is
dropped) with the VAE over a different feature map: ``o_0`` (oracle), ``z`` (the learned
encoder) and the full state. Then 100 episodes of each trained policy are rolled out and the
trajectories of the pusher and of the object of interest are plotted, as in the paper's
Figs. 5 and 6: a policy that explores what matters moves the object; one that explores the whole
state mostly moves the pusher.
"""

from __future__ import annotations

import json
import time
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
    from sb3_latent_bonus.experiments.algorithms import FastTRPO, LeanMlpPolicy
    from sb3_latent_bonus.experiments.run import ALGO_DEFAULTS

    row = get_method(method)
    if not row.state_bonus:
        raise ValueError(f"method must be a state-bonus method, one of {sorted(FEATURES)}, got {method!r}")
    torch.set_num_threads(1)
    venv = make_pusher_vec_env(n_envs=n_envs, seed=seed, env_kwargs={"task_id": task_id})
    setup = row.apply(venv, venv.get_attr("layout", [0])[0], encoder=encoder, beta=beta, pure_exploration=True)
    model = FastTRPO(LeanMlpPolicy, setup.venv, n_steps=n_steps, seed=seed, device="cpu", **ALGO_DEFAULTS["trpo"])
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


def plot_trajectories(trajectories: dict[str, dict[str, np.ndarray]], task_id: int, path: str | Path) -> Path:
    """Two figures side by side: pusher trajectories and object trajectories per method."""
    from sb3_latent_bonus.envs.tasks import sample_task
    from sb3_latent_bonus.plotting import pyplot, save_figure

    plt = pyplot()
    task = sample_task(task_id)
    methods = list(trajectories)
    fig, axes = plt.subplots(2, len(methods), figsize=(3.2 * len(methods), 6.4), dpi=120, squeeze=False)
    for col, m in enumerate(methods):
        for row, key in enumerate(("pusher", "object")):
            ax = axes[row][col]
            for traj in trajectories[m][key]:
                if key == "object" and np.abs(traj[-1] - traj[0]).max() < 1e-3:
                    continue  # the object was not moved in this episode
                ax.plot(traj[:, 0], traj[:, 1], color=COLORS[m], alpha=0.25, lw=0.8)
            ox, oy = task.objects[0]  # the default object of interest
            ax.add_patch(plt.Rectangle((ox - 0.04, oy - 0.04), 0.08, 0.08, color="red", zorder=3))
            ax.set_xlim(-1, 1)
            ax.set_ylim(-1, 1)
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(f"{key}: bonus over {FEATURES[m]}", fontsize=9)
    fig.suptitle(f"pure exploration, task {task_id}: 100 trajectories per policy (red: o_0 at the start)", fontsize=10)
    return save_figure(fig, path)


def run_exploration(
    out_dir: str | Path,
    task_id: int,
    total_steps: int,
    encoder: str | None = None,
    methods: tuple[str, ...] = ("oracle", "latent", "full"),
    episodes: int = 100,
    seed: int = 0,
    gif: bool = False,
) -> dict[str, Any]:
    """Train the pure explorers, roll them out, write ``exploration.png`` and ``exploration.json``
    (per method: fraction of episodes in which the object moved, mean object displacement, mean
    pusher path length).

    :param gif: also write ``exploration.gif``: one episode of each policy, side by side.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    trajectories, summary = {}, {}
    films: dict[str, list[np.ndarray]] = {}
    for m in methods:
        if m == "latent" and encoder is None:
            continue
        model = train_explorer(m, task_id, total_steps, encoder=encoder, seed=seed)
        if gif:
            films[m] = episode_frames(model, task_id, seed)
        traj = rollout_trajectories(model, task_id, episodes, seed)
        trajectories[m] = traj
        moved = np.abs(traj["object"][:, -1] - traj["object"][:, 0]).max(axis=1) > 1e-3
        summary[m] = {
            "object_moved_fraction": float(moved.mean()),
            "mean_object_displacement": float(
                np.linalg.norm(traj["object"][:, -1] - traj["object"][:, 0], axis=1).mean()
            ),
            "mean_pusher_path_length": float(np.linalg.norm(np.diff(traj["pusher"], axis=1), axis=2).sum(1).mean()),
        }
    png = plot_trajectories(trajectories, task_id, out / "exploration.png")
    animation = save_side_by_side_gif(films, out / "exploration.gif") if gif else None
    result = {
        "task_id": task_id,
        "total_steps": total_steps,
        "episodes": episodes,
        "methods": summary,
        "seconds": time.perf_counter() - t0,
        "figure": str(png),
        "animation": None if animation is None else str(animation),
    }
    atomic_write_text(out / "exploration.json", json.dumps(result, indent=1) + "\n")
    return result
