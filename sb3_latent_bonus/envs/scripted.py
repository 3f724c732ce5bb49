"""A scripted, noisy pushing controller for the object-pusher family, and the one loop that
rolls it out.

It is not part of the method: it gives a quick picture of a competent policy (the demo's
filmstrip), a fast, documented alternative to training RL agents on prior tasks
(:mod:`sb3_latent_bonus.envs.collect`) and the new-task rollouts that inspect-encoder probes.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any, NamedTuple

import numpy as np

from sb3_latent_bonus.envs.tasks import PusherLayout


class ScriptedPusher:
    """Go behind the object of interest (as seen from the goal), then push it to the goal.

    :param object_radius: the env's object radius.
    :param pusher_radius: the env's pusher radius.
    :param n_objects: the env's number of objects (to find the pusher and goal in observations).
    :param object_of_interest: index of the object to push.
    :param noise: standard deviation of Gaussian noise added to each action.
    :param seed: seeds the noise.
    """

    def __init__(
        self,
        object_radius: float = 0.08,
        pusher_radius: float = 0.05,
        n_objects: int = 7,
        object_of_interest: int = 0,
        noise: float = 0.3,
        seed: int | None = None,
    ) -> None:
        if noise < 0:
            raise ValueError(f"noise must be >= 0, got {noise}")
        self.contact = object_radius + pusher_radius
        self.layout = PusherLayout(n_objects, object_of_interest)
        self.noise = noise
        self.rng = np.random.default_rng(seed)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Return the action for ``obs``, in ``[-1, 1]^2``."""
        layout = self.layout
        o = np.asarray(obs[layout.interest], dtype=np.float64)
        p = np.asarray(obs[layout.pusher], dtype=np.float64)
        g = np.asarray(obs[layout.goal], dtype=np.float64)
        to_goal = g - o
        dist_goal = float(np.linalg.norm(to_goal))
        if dist_goal < 1e-6:
            direction = np.zeros(2)
        else:
            u = to_goal / dist_goal
            behind = o - u * (self.contact + 0.01)
            to_behind = behind - p
            aligned = float(np.linalg.norm(to_behind)) < 0.03
            if aligned:
                direction = u * min(1.0, 10 * dist_goal)  # push, slowing near the goal
            else:
                # Approach the point behind the object; swing around it if it is in the way.
                rel = p - o
                if float(np.dot(rel, u)) > -0.5 * self.contact and float(np.linalg.norm(rel)) < 2.5 * self.contact:
                    side = np.array([-u[1], u[0]])
                    if float(np.dot(rel, side)) < 0:
                        side = -side
                    direction = side - u
                else:
                    direction = to_behind
                n = float(np.linalg.norm(direction))
                direction = direction / n if n > 1e-9 else direction
        action = direction + self.noise * self.rng.standard_normal(2)
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    @classmethod
    def for_env(cls, env: Any, noise: float = 0.3, seed: int | None = None) -> ScriptedPusher:
        """A controller for an :class:`~sb3_latent_bonus.envs.object_pusher.ObjectPusherEnv`."""
        g = env.unwrapped.geometry
        return cls(g.object_radius, g.pusher_radius, g.n_objects, g.object_of_interest, noise, seed)


class ScriptedStep(NamedTuple):
    """One step of :func:`scripted_rollout`: the observation the step produced (the terminal
    one at an episode end), its task reward, how the episode ended, the action taken, and the
    observation the env holds after the step (the next episode's first one after a reset)."""

    obs: np.ndarray
    reward: float
    terminated: bool
    truncated: bool
    action: np.ndarray
    next_obs: np.ndarray


def scripted_rollout(
    env: Any, steps: int, noise: float = 0.5, seed: int = 0, max_episode_steps: int = 100
) -> Iterator[ScriptedStep]:
    """Run a noisy :class:`ScriptedPusher` for ``steps`` steps on an unwrapped pusher env,
    resetting it every ``max_episode_steps``; the noise of each episode is drawn from
    ``[0, noise]`` (the first episode's is ``noise``), so some episodes push well and others
    wander."""
    rng = np.random.default_rng(seed)
    policy = ScriptedPusher.for_env(env, noise, seed)
    obs, _ = env.reset(seed=seed)
    t = 0
    for _ in range(steps):
        action = policy(obs)
        produced, reward, terminated, _, _ = env.step(action)
        t += 1
        truncated = t >= max_episode_steps
        obs = produced
        if terminated or truncated:
            obs, _ = env.reset()
            policy.noise = float(rng.uniform(0, noise))
            t = 0
        yield ScriptedStep(produced, float(reward), bool(terminated), truncated, np.asarray(action, np.float32), obs)


def pusher_new_task_states(
    task_ids: Sequence[int], steps: int = 4000, noise: float = 0.5, seed: int = 0, **env_kwargs: Any
) -> list[np.ndarray]:
    """Rollout states of a noisy scripted pusher on each new task (fixed layout, as the bonus
    sees a new task): one ``(steps, obs_dim)`` array per task, for the probes of
    :mod:`sb3_latent_bonus.inspect_encoder`."""
    from sb3_latent_bonus.envs.object_pusher import ObjectPusherEnv

    return [
        np.asarray(
            [s.obs for s in scripted_rollout(ObjectPusherEnv(task_id=task_id, **env_kwargs), steps, noise, seed + j)]
        )
        for j, task_id in enumerate(task_ids)
    ]
