"""Why did a run (not) turn a found reward into a solved task? One figure and one JSON per run,
and an animated GIF of its trained policy (:func:`record_run`).

:func:`diagnose_run` reads a folder written by :func:`~sb3_latent_bonus.experiments.run.run_one`
and puts side by side:

- a filmstrip of the first training episode that reached the goal (``first_success.npz``);
- filmstrips of the trained policy on the same task, sampled (as in training) and with its mean
  action;
- the per-rollout diagnostics of its ``progress.csv``: the policy's action std, the success
  rate, the bonus's share of the rewards and advantages, whether the bonus is on, and the
  critic's explained variance.

``diagnosis.json`` holds the trained policy's success over ``episodes`` episodes (sampled and
mean action), the fraction of its sampled actions that the action box clips, and the last
rollout's diagnostics.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

#: progress.csv keys shown in the diagnosis, with their panel titles.
CURVES = {
    "train/std": "policy action std",
    "rollout/reached_rate": "success (goal reached, last 100 episodes)",
    "bonus/reward_share": "bonus share of |reward|",
    "bonus/advantage_share": "bonus share of |advantage|",
    "bonus/on": "bonus on",
    "train/explained_variance": "critic explained variance",
}


def read_progress(path: str | Path) -> dict[str, np.ndarray]:
    """The columns of an SB3 ``progress.csv`` as float arrays (``nan`` where a row has no value)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    keys = rows[0].keys() if rows else []
    return {k: np.array([float(r[k]) if r.get(k) not in (None, "") else math.nan for r in rows]) for k in keys}


def policy_episodes(
    model: Any, env: Any, episodes: int, deterministic: bool, seed: int = 0
) -> tuple[list[np.ndarray], list[bool], float]:
    """Roll ``model`` out on ``env``: each episode's observations ``(steps + 1, obs_dim)``, whether
    it reached the goal, and the fraction of action entries outside ``[-1, 1]`` (clipped).

    A model with gSDE (``use_sde=True``) draws its exploration noise as training would if every
    episode were a rollout: at every episode's start (training draws it at every rollout's
    start) and every ``sde_sample_freq`` steps after it when that is positive; otherwise every
    sampled episode would share one noise draw."""
    import torch

    use_sde = bool(getattr(model, "use_sde", False))
    sample_freq = int(getattr(model, "sde_sample_freq", -1))
    trajectories, reached, clipped, total = [], [], 0, 0
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        seen, hit, done = [obs.copy()], False, False
        while not done:
            step = len(seen) - 1
            if use_sde and not deterministic and (step == 0 or (sample_freq > 0 and step % sample_freq == 0)):
                model.policy.reset_noise(1)
            with torch.no_grad():  # the action before SB3's predict() clips it to the box
                obs_tensor, _ = model.policy.obs_to_tensor(obs)
                dist = model.policy.get_distribution(obs_tensor)
                action = dist.get_actions(deterministic=deterministic).cpu().numpy()[0]
            clipped += int(np.sum(np.abs(action) > 1.0))
            total += action.size
            obs, reward, terminated, truncated, _ = env.step(np.clip(action, -1.0, 1.0))
            seen.append(obs.copy())
            hit = hit or reward > 0
            done = terminated or truncated
        trajectories.append(np.asarray(seen))
        reached.append(hit)
    return trajectories, reached, clipped / max(total, 1)


def filmstrip(obs: np.ndarray, env: Any, frames: int = 6, size: int = 96) -> np.ndarray:
    """``frames`` renders of an episode's observations side by side, with the object's path so far."""
    from PIL import Image, ImageDraw

    from sb3_latent_bonus.envs.rendering import render_frame

    layout = env.unwrapped.layout
    u = env.unwrapped
    times = np.linspace(0, len(obs) - 1, frames).round().astype(int)
    tiles = []
    scale = (size - 1) / 2.0
    for t in times:
        o = obs[t]
        objects = np.stack([o[layout.object(k)] for k in range(layout.n_objects)])
        frame = render_frame(
            objects,
            o[layout.pusher],
            o[layout.goal],
            u.geometry.object_radius,
            u.geometry.pusher_radius,
            u.delta,
            layout.object_of_interest,
            size,
        )
        image = Image.fromarray(frame)
        draw = ImageDraw.Draw(image)
        path = [((x + 1) * scale, (1 - y) * scale) for x, y in obs[: t + 1, layout.interest]]
        if len(path) > 1:
            draw.line(path, fill=(40, 170, 60), width=1)
        path = [((x + 1) * scale, (1 - y) * scale) for x, y in obs[: t + 1, layout.pusher]]
        if len(path) > 1:
            draw.line(path, fill=(120, 120, 120), width=1)
        draw.text((2, 1), f"t={t}", fill=(0, 0, 0))
        tiles.append(np.asarray(image))
    return np.concatenate(tiles, axis=1)


def load_run(run_dir: str | Path, render_mode: str | None = None) -> tuple[dict[str, Any], Any, Any]:
    """A finished run's resolved spec (``config.json``), its trained model (``model.zip``; SB3
    unpickles it, so load only runs you trust) and a fresh env of its task."""
    import gymnasium as gym

    from sb3_latent_bonus import ENV_ID
    from sb3_latent_bonus.experiments.algorithms import FastPPO, FastTRPO

    run = Path(run_dir)
    config_path, model_path = run / "config.json", run / "model.zip"
    for p in (config_path, model_path):
        if not p.is_file():
            raise FileNotFoundError(f"{p} not found: is {run} a finished run folder (train --out)?")
    spec = json.loads(config_path.read_text())
    algo_class: Any = FastTRPO if spec["algo"] == "trpo" else FastPPO
    model = algo_class.load(model_path, device="cpu")
    env = gym.make(ENV_ID, task_id=spec["task_id"], render_mode=render_mode, **spec.get("env_kwargs", {}))
    return spec, model, env


def record_run(
    run_dir: str | Path,
    out: str | Path | None = None,
    episodes: int = 1,
    deterministic: bool = False,
    size: int = 256,
    seed: int = 0,
) -> dict[str, Any]:
    """Write an animated GIF of a run's trained policy on its task (Pillow; plays in any
    browser), one frame per env step at the env's 50 frames per second.

    :param out: the GIF's path (default: ``RUN_DIR/policy.gif``).
    :param episodes: episodes, one after the other.
    :param deterministic: the policy's mean action instead of sampled actions.
    :param size: frame side in pixels.
    :return: the path, the number of frames and whether each episode reached the goal.
    """
    from PIL import Image

    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    if size < 16:
        raise ValueError(f"size must be >= 16, got {size}")
    run = Path(run_dir)
    dest = Path(out) if out is not None else run / "policy.gif"
    if dest.suffix.lower() != ".gif":
        raise ValueError(f"out must end in .gif, got {dest}")
    spec, model, env = load_run(run, render_mode="rgb_array")
    env.unwrapped.render_size = size
    frames: list[Any] = []
    reached: list[bool] = []
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        frames.append(Image.fromarray(env.render()))
        done, hit = False, False
        while not done:
            action, _ = model.predict(obs, deterministic=deterministic)
            obs, reward, terminated, truncated, _ = env.step(action)
            frames.append(Image.fromarray(env.render()))
            hit = hit or reward > 0
            done = terminated or truncated
        reached.append(hit)
    env.close()
    dest.parent.mkdir(parents=True, exist_ok=True)
    fps = int(env.metadata.get("render_fps", 50))
    frames[0].save(dest, save_all=True, append_images=frames[1:], duration=round(1000 / fps), loop=0)
    run_id = f"{spec['algo']}-{spec['method']}-task{spec['task_id']}-seed{spec['seed']}"
    return {"run_id": run_id, "path": str(dest), "frames": len(frames), "episodes": episodes, "reached_goal": reached}


def diagnose_run(run_dir: str | Path, episodes: int = 20, out: str | Path | None = None) -> dict[str, Any]:
    """Write ``diagnosis.png`` and ``diagnosis.json`` for the run in ``run_dir`` (see the module
    docstring); returns what the JSON holds.

    :param episodes: episodes of the trained policy per mode (sampled, mean action).
    :param out: folder of the two files (default: ``run_dir``).
    """
    from sb3_latent_bonus.plotting import pyplot, save_figure
    from sb3_latent_bonus.serialization import atomic_write_text

    run = Path(run_dir)
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    spec, model, env = load_run(run)
    sampled, sampled_hit, clip_rate = policy_episodes(model, env, episodes, deterministic=False, seed=spec["seed"])
    mean, mean_hit, _ = policy_episodes(model, env, episodes, deterministic=True, seed=spec["seed"])
    first = run / "first_success.npz"
    first_obs, first_step = None, None
    if first.is_file():
        with np.load(first, allow_pickle=False) as data:
            first_obs, first_step = data["obs"], int(data["step"])
    progress = read_progress(run / "progress.csv") if (run / "progress.csv").is_file() else {}

    plt = pyplot()
    fig = plt.figure(figsize=(12, 9.5), dpi=110)
    grid = fig.add_gridspec(5, 3, height_ratios=[1, 1, 1, 0.9, 0.9])
    results = json.loads((run / "results.json").read_text()) if (run / "results.json").is_file() else {}
    if first_obs is not None:
        first_title = f"first training episode that reached the goal (ended at step {first_step})"
    elif results.get("steps_to_first_success") is not None:
        first_step = int(results["steps_to_first_success"])
        first_title = f"first success at step {first_step} (its episode was not saved: runs before 0.3)"
    else:
        first_title = "no training episode reached the goal"
    strips = [
        (first_obs, first_title),
        (
            sampled[int(np.argmax(sampled_hit))] if any(sampled_hit) else sampled[0],
            f"trained policy, sampled actions: {np.mean(sampled_hit):.0%} of {episodes} episodes reach the goal",
        ),
        (
            mean[int(np.argmax(mean_hit))] if any(mean_hit) else mean[0],
            f"trained policy, mean action: {np.mean(mean_hit):.0%} of {episodes} episodes reach the goal",
        ),
    ]
    for row, (obs, title) in enumerate(strips):
        ax = fig.add_subplot(grid[row, :])
        if obs is not None:
            ax.imshow(filmstrip(obs, env))
        ax.set_title(title, fontsize=9)
        ax.axis("off")
    steps = progress.get("time/total_timesteps")
    if "rollout/reached_rate" not in progress and "bonus/success_rate" in progress:  # runs before 0.3
        progress["rollout/reached_rate"] = progress["bonus/success_rate"]
    for k, (key, title) in enumerate(CURVES.items()):
        ax = fig.add_subplot(grid[3 + k // 3, k % 3])
        if steps is not None and key in progress:
            ax.plot(steps, progress[key], lw=1)
            if first_step is not None:
                ax.axvline(first_step, color="red", lw=0.8, ls="--")
        else:
            ax.text(0.5, 0.5, "not logged", ha="center", va="center", transform=ax.transAxes)
        ax.set_title(title, fontsize=9)
        ax.tick_params(labelsize=7)
    fig.suptitle(
        f"{spec['algo']} {spec['method']} on task {spec['task_id']}, seed {spec['seed']} (red dashes: first success)",
        fontsize=10,
    )
    fig.tight_layout()
    dest = Path(out) if out is not None else run
    dest.mkdir(parents=True, exist_ok=True)
    png = save_figure(fig, dest / "diagnosis.png")
    last = {k: float(v[np.isfinite(v)][-1]) for k, v in progress.items() if k in CURVES and np.isfinite(v).any()}
    result = {
        "run_id": f"{spec['algo']}-{spec['method']}-task{spec['task_id']}-seed{spec['seed']}",
        "episodes": episodes,
        "sampled_success": float(np.mean(sampled_hit)),
        "mean_action_success": float(np.mean(mean_hit)),
        "clipped_action_fraction": clip_rate,
        "first_success_step": first_step,
        "last_rollout": last,
        "figure": str(png),
    }
    atomic_write_text(dest / "diagnosis.json", json.dumps(result, indent=1) + "\n")
    env.close()
    return result
