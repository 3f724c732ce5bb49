"""A scripted, noisy pushing controller for the object-pusher family.

It is not part of the method: it gives a quick picture of a competent policy (the demo's
filmstrip) and a fast, documented alternative to training RL agents on prior tasks.
"""

from __future__ import annotations

import numpy as np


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
        self.n_objects = n_objects
        self.k = object_of_interest
        self.noise = noise
        self.rng = np.random.default_rng(seed)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Return the action for ``obs``, in ``[-1, 1]^2``."""
        o = np.asarray(obs[2 * self.k : 2 * self.k + 2], dtype=np.float64)
        p = np.asarray(obs[2 * self.n_objects : 2 * self.n_objects + 2], dtype=np.float64)
        g = np.asarray(obs[2 * self.n_objects + 2 : 2 * self.n_objects + 4], dtype=np.float64)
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
