"""The 2D object-pusher environment of the paper (its Appendix B), built on pymunk."""

from __future__ import annotations

import gc
import math
from collections.abc import Callable
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import pymunk
import pymunk.batch
from gymnasium import spaces

from sb3_latent_bonus.envs.tasks import (
    PusherGeometry,
    PusherLayout,
    PusherTask,
    check_fits,
    place_distractors,
    sample_task,
)

REWARD_TYPES = ("linear", "paper", "binary")
_POSITION = pymunk.batch.BodyFields.POSITION
_WALL_RADIUS = 0.1
_OBJECT, _WALL = 1, 2
#: resets between the env's checks that a full garbage collection ran (see
#: ``ObjectPusherEnv._collect_old_spaces``): at most this many old spaces, about 1.8 MB, wait.
GC_EVERY_RESETS = 128
_MAX_NOISE_TRIES = 100
_MAX_LAYOUT_TRIES = 1000


def goal_reward(distance: float, delta: float, reward_type: str) -> float:
    """The sparse task reward :math:`1\\{d < \\delta\\}\\, f(d)`.

    :param distance: :math:`d(o, g)`, distance between the object of interest and the goal.
    :param delta: radius of the rewarded circle around the goal.
    :param reward_type: ``"linear"``: :math:`f(d) = 1 - d/\\delta`, largest at the goal (the
        default); ``"paper"``: :math:`f(d) = d^2`, the paper's literal form, which pays more
        for being farther from the goal inside the circle; ``"binary"``: :math:`f(d) = 1`.

    >>> goal_reward(0.05, 0.1, "linear"), goal_reward(0.05, 0.1, "paper"), goal_reward(0.2, 0.1, "binary")
    (0.5, 0.0025000000000000005, 0.0)
    """
    if distance >= delta:
        return 0.0
    if reward_type == "linear":
        return 1.0 - distance / delta
    if reward_type == "paper":
        return distance * distance
    if reward_type == "binary":
        return 1.0
    raise ValueError(f"reward_type must be one of {REWARD_TYPES}, got {reward_type!r}")


class ObjectPusherEnv(gym.Env[np.ndarray, np.ndarray]):
    """A pusher pushes one object of interest, among others, onto a goal; sparse reward.

    **Description.** A top-down 2x2 arena :math:`[-1, 1]^2` with walls holds ``n_objects``
    circular objects and a circular pusher. The pusher is kinematic and velocity-controlled:
    it moves exactly as commanded and pushes objects it touches; objects push each other and
    slide to a halt under damping (no gravity). Object ``object_of_interest`` (green in the
    rendering) must be brought to the goal (a red square). A task fixes the initial positions
    of everything and the goal; tasks are drawn from the family by an integer task id
    (:func:`~sb3_latent_bonus.envs.sample_task`).

    **Action space.** ``Box(-1, 1, (2,), float32)``: the pusher velocity in units of
    ``pusher_speed``. Actions outside the box are clipped. The pusher stops at the walls.

    **Observation space.** ``Box(-1, 1, (2 * n_objects + 4,), float32)``:
    ``[o_0, ..., o_{n-1}, pusher, goal]``, each an (x, y) centre; 18 values by default. Every
    observation lies inside the box: object centres stay within
    ``[-1 + object_radius, 1 - object_radius]``.

    **Rewards.** :math:`R = 1\\{d < \\delta\\} f(d)` with :math:`d` the distance between the
    object of interest and the goal; see :func:`goal_reward` for ``reward_type``. ``info``
    holds ``distance`` and ``is_success`` (:math:`d < \\delta`).

    **Starting state.** The task's positions; with ``reset_noise > 0`` each position gets
    uniform noise in ``[-reset_noise, reset_noise]``; with ``randomize_distractors=True`` the
    other objects get a fresh random layout every episode (the object of interest, the pusher
    and the goal stay the task's). Both draw from ``self.np_random``.

    **Episode end.** Never terminates; truncated after ``max_episode_steps`` (100 when made
    with ``gym.make("sb3_latent_bonus/ObjectPusher-v0")``).

    **Arguments.**

    :param task_id: id of the task of the family (default 0); ignored if ``task`` is given.
    :param task: an explicit :class:`~sb3_latent_bonus.envs.PusherTask`.
    :param n_objects: number of objects (default 7).
    :param object_radius: radius of each object (default 0.08).
    :param pusher_radius: radius of the pusher (default 0.05).
    :param object_of_interest: index of the object to push to the goal (default 0).
    :param delta: radius of the rewarded circle (default 0.1, as in the paper).
    :param reward_type: ``"linear"`` (default), ``"paper"`` or ``"binary"``.
    :param goal_distance: (min, max) distance between object of interest and goal in the tasks
        (default (0.4, 0.8)).
    :param pusher_distance: (min, max) distance between pusher and object of interest at the
        start of a task (default (0.2, 0.5): close enough that exploring around the start finds
        the object, far enough that the pusher never starts touching it).
    :param damping: fraction of its velocity a free object keeps after one second (pymunk's
        ``Space.damping``; default 0.5: a pushed object slides on for a while, as on a table.
        At 0.05, the prototype's value read as pymunk's damping, TRPO with the oracle bonus never
        solved a new task; see the docs page "The object-pusher family").
    :param friction: Coulomb friction of every shape (objects, pusher, walls; default 0.5).
    :param pusher_speed: pusher speed for an action of norm 1 per axis, units/second (default 1).
    :param dt: seconds per env step (default 0.02).
    :param substeps: physics substeps per env step (default 5).
    :param randomize_distractors: new random layout of the other objects every episode.
    :param reset_noise: half-width of the uniform noise added to the initial positions.
    :param render_mode: ``None`` or ``"rgb_array"`` (needs no display).
    :param render_size: side of the rendered square image in pixels (default 256).

    **Version history.** ``v0``: initial version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}  # noqa: RUF012  (gymnasium declares it so)

    def __init__(
        self,
        task_id: int = 0,
        task: PusherTask | None = None,
        n_objects: int = 7,
        object_radius: float = 0.08,
        pusher_radius: float = 0.05,
        object_of_interest: int = 0,
        delta: float = 0.1,
        reward_type: str = "linear",
        goal_distance: tuple[float, float] = (0.4, 0.8),
        pusher_distance: tuple[float, float] = (0.2, 0.5),
        damping: float = 0.5,
        friction: float = 0.5,
        pusher_speed: float = 1.0,
        dt: float = 0.02,
        substeps: int = 5,
        randomize_distractors: bool = False,
        reset_noise: float = 0.0,
        render_mode: str | None = None,
        render_size: int = 256,
    ) -> None:
        super().__init__()
        _check_int("n_objects", n_objects, 1)
        _check_int("substeps", substeps, 1)
        _check_int("render_size", render_size, 16)
        for name, value in (
            ("object_radius", object_radius),
            ("pusher_radius", pusher_radius),
            ("delta", delta),
            ("pusher_speed", pusher_speed),
            ("dt", dt),
        ):
            _check_positive(name, value)
        if not 0 < damping <= 1:
            raise ValueError(f"damping must be in (0, 1] (velocity kept per second), got {damping}")
        if not (isinstance(friction, (int, float)) and 0 <= friction <= 10):
            raise ValueError(f"friction must be in [0, 10], got {friction!r}")
        if not 0 <= reset_noise < 0.5:
            raise ValueError(f"reset_noise must be in [0, 0.5), got {reset_noise}")
        if isinstance(object_of_interest, bool) or not isinstance(object_of_interest, int):
            raise ValueError(f"object_of_interest must be an int, got {object_of_interest!r}")
        if not 0 <= object_of_interest < n_objects:
            raise ValueError(f"object_of_interest must be in [0, n_objects={n_objects}), got {object_of_interest}")
        if reward_type not in REWARD_TYPES:
            raise ValueError(f"reward_type must be one of {REWARD_TYPES}, got {reward_type!r}")
        if len(goal_distance) != 2 or not 0 < goal_distance[0] <= goal_distance[1]:
            raise ValueError(f"goal_distance must be (min, max) with 0 < min <= max, got {goal_distance}")
        if len(pusher_distance) != 2 or not object_radius + pusher_radius < pusher_distance[0] <= pusher_distance[1]:
            raise ValueError(
                "pusher_distance must be (min, max) with object_radius + pusher_radius < min <= max, "
                f"got {pusher_distance}"
            )
        if object_radius >= 0.5 or pusher_radius >= 0.5:
            raise ValueError("object_radius and pusher_radius must be < 0.5 to fit in the 2x2 arena")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.geometry = PusherGeometry(
            n_objects=n_objects,
            object_radius=float(object_radius),
            pusher_radius=float(pusher_radius),
            object_of_interest=object_of_interest,
            goal_distance=(float(goal_distance[0]), float(goal_distance[1])),
            pusher_distance=(float(pusher_distance[0]), float(pusher_distance[1])),
        )
        check_fits(self.geometry)
        self.delta = float(delta)
        self.reward_type = reward_type
        self.damping = float(damping)
        self.friction = float(friction)
        self.pusher_speed = float(pusher_speed)
        self.dt = float(dt)
        self.substeps = substeps
        self.randomize_distractors = bool(randomize_distractors)
        self.reset_noise = float(reset_noise)
        self.render_mode = render_mode
        self.render_size = render_size
        self.task = self._resolve_task(task_id, task)

        #: where each factor lies in an observation
        self.layout = self.geometry.layout
        n_obs = self.layout.size
        self.observation_space = spaces.Box(-1.0, 1.0, shape=(n_obs,), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)

        self._sub_dt = self.dt / substeps
        self._obs = np.zeros(n_obs, dtype=np.float64)
        self._n_positions = self.layout.positions.stop
        self._pusher_index = self.layout.pusher.start
        self._interest_index = self.layout.interest.start
        self._step_length = self.pusher_speed * self.dt
        self._inv_dt = 1.0 / self.dt
        self._pusher_bound = self.geometry.pusher_bound
        self._space: pymunk.Space | None = None
        self._resets_since_check = 0
        self._full_collections_seen = gc.get_stats()[2]["collections"]
        self._reader: _FastBodies | None = None
        self._objects: list[pymunk.Body] = []
        self._pusher: pymunk.Body | None = None
        self._wall_contacts = [0]

    # ------------------------------------------------------------------ tasks

    def _resolve_task(self, task_id: int, task: PusherTask | None) -> PusherTask:
        if task is None:
            return sample_task(task_id, self.geometry)
        if not isinstance(task, PusherTask):
            raise ValueError(f"task must be a PusherTask, got {type(task).__name__}")
        task.validate(self.geometry)
        return task

    def set_task(self, task_id: int = 0, task: PusherTask | None = None) -> None:
        """Switch to another task of the family; takes effect at the next ``reset``."""
        self.task = self._resolve_task(task_id, task)

    @staticmethod
    def observation_factors(n_objects: int = 7) -> dict[str, slice]:
        """Name of each state factor and its slice of the observation.

        >>> ObjectPusherEnv.observation_factors(2)
        {'o_0': slice(0, 2, None), 'o_1': slice(2, 4, None), 'pusher': slice(4, 6, None), 'goal': slice(6, 8, None)}
        """
        return PusherLayout(n_objects).factors()

    def _initial_layout(self) -> tuple[list[tuple[float, float]], tuple[float, float]]:
        task = self.task
        objects = list(task.objects)
        pusher = task.pusher
        geometry = self.geometry
        k = geometry.object_of_interest

        def uniform(low: float, high: float) -> float:
            return float(self.np_random.uniform(low, high))

        if self.randomize_distractors:
            for _ in range(_MAX_LAYOUT_TRIES):
                layout = place_distractors(geometry, uniform, objects[k], pusher, task.goal)
                if layout is not None:
                    objects = layout
                    break
            else:
                raise RuntimeError("could not place the distractor objects; reduce n_objects")
        if self.reset_noise > 0:
            for _ in range(_MAX_NOISE_TRIES):
                noise = self.np_random.uniform(-self.reset_noise, self.reset_noise, size=(len(objects) + 1, 2))
                cand = PusherTask(
                    objects=tuple((x + dx, y + dy) for (x, y), (dx, dy) in zip(objects, noise[:-1], strict=False)),
                    pusher=(pusher[0] + noise[-1, 0], pusher[1] + noise[-1, 1]),
                    goal=task.goal,
                )
                try:
                    cand.validate(geometry)
                except ValueError:
                    continue
                return [(float(x), float(y)) for x, y in cand.objects], (float(cand.pusher[0]), float(cand.pusher[1]))
        return objects, pusher

    # ---------------------------------------------------------------- physics

    def _build_space(self, objects: list[tuple[float, float]], pusher: tuple[float, float]) -> _FastBodies:
        self._collect_old_spaces()
        space = pymunk.Space()
        space.damping = self.damping
        # pymunk's default slop (0.1) is a tenth of the arena: allow only tiny overlaps.
        space.collision_slop = 1e-3
        r = self.geometry.object_radius
        moment = pymunk.moment_for_circle(1.0, 0.0, r)
        self._objects = []
        for pos in objects:
            body = pymunk.Body(1.0, moment)
            body.position = pos
            shape = pymunk.Circle(body, r)
            shape.friction = self.friction
            shape.elasticity = 0.0
            shape.collision_type = _OBJECT
            space.add(body, shape)
            self._objects.append(body)
        pusher_body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        pusher_body.position = pusher
        pusher_shape = pymunk.Circle(pusher_body, self.geometry.pusher_radius)
        pusher_shape.friction = self.friction
        space.add(pusher_body, pusher_shape)
        self._pusher = pusher_body
        w = 1.0 + _WALL_RADIUS
        corners = [(-w, -w), (w, -w), (w, w), (-w, w)]
        for a, b in zip(corners, corners[1:] + corners[:1], strict=False):
            wall = pymunk.Segment(space.static_body, a, b, _WALL_RADIUS)
            wall.friction = self.friction
            wall.collision_type = _WALL
            space.add(wall)
        # Count object-wall contacts, so the arena bound is enforced only while one exists.
        contacts = self._wall_contacts = [0]

        def begin(arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
            contacts[0] += 1

        def separate(arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
            contacts[0] -= 1

        space.on_collision(_OBJECT, _WALL, begin=begin, separate=separate)
        self._space = space
        self._goal_x, self._goal_y = float(self.task.goal[0]), float(self.task.goal[1])
        self._reader = reader = _FastBodies(space, pusher_body, self._n_positions)
        self._space_step = reader.step
        return reader

    def _collect_old_spaces(self) -> None:
        """Free the spaces of earlier episodes where nothing else does.

        Every reset builds a new pymunk Space. pymunk's bodies, shapes and spaces hold reference
        cycles (their C structs point back at them), so only Python's full garbage collection
        frees an old one, about 14 KB of Chipmunk memory. A process that holds many long-lived
        objects and allocates few new ones, such as a ``SubprocVecEnv`` worker that imported
        torch, may never run a full collection on its own, and grew by that much per episode
        (issue 12's soak; a TRPO training process ran none in 32k steps either). So every
        ``GC_EVERY_RESETS`` resets, if no full collection ran in the process since it last
        looked, the env runs one (tens of ms: about 1% of a paper run). Collecting only the young
        generations does not help: it moves the running episode's space into the old one.
        """
        self._resets_since_check += 1
        if self._resets_since_check < GC_EVERY_RESETS:
            return
        self._resets_since_check = 0
        if gc.isenabled() and gc.get_stats()[2]["collections"] == self._full_collections_seen:
            gc.collect()
        self._full_collections_seen = gc.get_stats()[2]["collections"]

    def _keep_inside(self, positions: np.ndarray) -> None:
        """Put back objects that the pusher squeezed into a wall, and stop the pusher there.

        Called only while an object touches a wall: an object can leave the arena only through
        a wall it touches (it moves far less than a wall's thickness per substep). An object
        held at the wall is rigid for the pusher: a pusher that overlaps it is moved back to
        touching distance, as a real pusher would be blocked.
        """
        g = self.geometry
        bound = g.object_bound
        j = self._pusher_index
        for k, body in enumerate(self._objects):
            x, y = float(positions[2 * k]), float(positions[2 * k + 1])
            if abs(x) <= bound and abs(y) <= bound:
                continue
            vx, vy = body.velocity
            cx, cy = min(max(x, -bound), bound), min(max(y, -bound), bound)
            body.position = (cx, cy)
            body.velocity = (0.0 if cx != x else vx, 0.0 if cy != y else vy)
            positions[2 * k], positions[2 * k + 1] = cx, cy
            px, py = float(positions[j]), float(positions[j + 1])
            dx, dy = px - cx, py - cy
            d = math.hypot(dx, dy)
            contact = g.object_radius + g.pusher_radius
            if d < contact:
                if d < 1e-9:  # pusher on the centre: back off towards the arena's centre
                    dx, dy, d = -cx, -cy, max(math.hypot(cx, cy), 1e-9)
                pb = g.pusher_bound
                nx = min(max(cx + dx / d * contact, -pb), pb)
                ny = min(max(cy + dy / d * contact, -pb), pb)
                assert self._pusher is not None
                self._pusher.position = (nx, ny)
                self._pusher.velocity = (0.0, 0.0)
                positions[j], positions[j + 1] = nx, ny

    # -------------------------------------------------------------- gym API

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset to the task's initial state.

        :param seed: seeds ``self.np_random`` (reset noise and distractor layouts).
        :param options: ``{"task_id": int}`` or ``{"task": PusherTask}`` switches the task first.
        """
        super().reset(seed=seed)
        if options:
            unknown = set(options) - {"task_id", "task"}
            if unknown:
                raise ValueError(f"unknown reset options {sorted(unknown)}; use 'task_id' or 'task'")
            self.set_task(options.get("task_id", 0), options.get("task"))
        objects, pusher = self._initial_layout()
        reader = self._build_space(objects, pusher)
        obs = self._obs
        obs[self.layout.goal] = self.task.goal
        obs[self.layout.positions] = reader.read()
        observation, _, info = self._observation_and_info()
        return observation, info

    def _observation_and_info(self) -> tuple[np.ndarray, float, dict[str, Any]]:
        obs = self._obs
        k = self._interest_index
        distance = math.hypot(obs.item(k) - self._goal_x, obs.item(k + 1) - self._goal_y)
        delta = self.delta
        reward = 0.0 if distance >= delta else goal_reward(distance, delta, self.reward_type)
        return obs.astype(np.float32), reward, {"distance": distance, "is_success": distance < delta}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Move the pusher for ``dt`` seconds at the commanded velocity."""
        # This is the hot path: plain comparisons instead of min/max/np.clip, locals instead of
        # attribute lookups; the physics itself costs only ~1 us per substep.
        reader = self._reader
        if reader is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        obs = self._obs
        j = self._pusher_index
        px, py = obs.item(j), obs.item(j + 1)
        ax, ay = float(action[0]), float(action[1])
        # Clip the action and stop at the walls: aim at a target inside the arena.
        ax = 1.0 if ax > 1.0 else (-1.0 if ax < -1.0 else ax)
        ay = 1.0 if ay > 1.0 else (-1.0 if ay < -1.0 else ay)
        step, bound, inv_dt = self._step_length, self._pusher_bound, self._inv_dt
        tx, ty = px + step * ax, py + step * ay
        tx = bound if tx > bound else (-bound if tx < -bound else tx)
        ty = bound if ty > bound else (-bound if ty < -bound else ty)
        reader.set_velocity(reader.pusher_handle, ((tx - px) * inv_dt, (ty - py) * inv_dt))
        space_step, sub_dt = self._space_step, self._sub_dt
        for _ in range(self.substeps):
            space_step(sub_dt)
        positions = reader.read()
        if self._wall_contacts[0]:
            self._keep_inside(positions)
        obs[: self._n_positions] = positions
        k = self._interest_index
        distance = math.hypot(obs.item(k) - self._goal_x, obs.item(k + 1) - self._goal_y)
        delta = self.delta
        reward = 0.0 if distance >= delta else goal_reward(distance, delta, self.reward_type)
        return obs.astype(np.float32), reward, False, False, {"distance": distance, "is_success": distance < delta}

    def render(self) -> np.ndarray | None:
        """Return an RGB image (H, W, 3) of the arena; object of interest green, goal red."""
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; use render_mode='rgb_array'")
            return None
        from sb3_latent_bonus.envs.rendering import render_frame

        if self._space is None:
            raise gym.error.ResetNeeded("call reset() before render()")
        obs, layout = self._obs, self.layout
        return render_frame(
            objects=obs[: layout.pusher.start].reshape(-1, 2),
            pusher=obs[layout.pusher],
            goal=obs[layout.goal],
            object_radius=self.geometry.object_radius,
            pusher_radius=self.geometry.pusher_radius,
            delta=self.delta,
            object_of_interest=self.geometry.object_of_interest,
            size=self.render_size,
        )


def _set_body_velocity(body: pymunk.Body, velocity: tuple[float, float]) -> None:
    body.velocity = velocity


class _FastBodies:
    """Reads the centres of all bodies of a space into a float64 array and sets the pusher's
    velocity, with as little Python as possible (the env's hot path).

    pymunk iterates the dynamic and kinematic bodies in the order they were added, then the
    static body that holds the walls, whose entry is dropped. The fast path calls the C
    iterator behind :func:`pymunk.batch.get_space_bodies` with a preallocated request and reads
    the result through one NumPy view that lives as long as the space (the body count never
    changes, so the array is never reallocated), and steps the space with ``cpSpaceStep``
    directly. If pymunk's internals change, the public functions are used instead; both give
    the same numbers (tested).
    """

    def __init__(self, space: pymunk.Space, pusher: pymunk.Body, n_positions: int, fast: bool = True) -> None:
        self._space = space
        #: ``set_velocity(pusher_handle, (vx, vy))`` sets the pusher's velocity.
        self.set_velocity: Callable[[Any, tuple[float, float]], None] = _set_body_velocity
        self.pusher_handle: Any = pusher
        #: ``step(dt)`` advances the space by ``dt`` seconds.
        self.step: Callable[[float], Any] = space.step
        self._n = n_positions
        self._buffer = pymunk.batch.Buffer()
        pymunk.batch.get_space_bodies(space, _POSITION, self._buffer)
        self._view = np.frombuffer(self._buffer.float_buf(), dtype=np.float64)[:n_positions]
        self._fast = None
        if fast:
            try:
                from pymunk.batch import ffi, lib

                request = ffi.new("pmBatchedData *")
                request.fields = _POSITION.value
                request.floatArray = self._buffer._float_arr
                request.intArray = self._buffer._int_arr
                iterator = ffi.addressof(lib, "pmSpaceBodyGetIteratorFuncBatched")
                self._fast = (lib.cpSpaceEachBody, space._space, iterator, request, self._buffer._float_arr)
                self.set_velocity, self.pusher_handle = lib.cpBodySetVelocity, pusher._body
                # Space.step checks new bodies' masses, then calls cpSpaceStep and runs the
                # add/remove/post-step queues, which this env never fills: after the check,
                # calling cpSpaceStep is the same step without a third of its cost.
                for body in space.bodies:
                    if body.body_type == pymunk.Body.DYNAMIC and not (0 < body.mass < math.inf and body.moment > 0):
                        raise ValueError(f"dynamic bodies need a finite mass > 0 and a moment > 0, got {body}")
                space._bodies_to_check.clear()
                c_space, space_step = space._space, lib.cpSpaceStep
                self.step = lambda dt: space_step(c_space, dt)
            except (ImportError, AttributeError):  # pragma: no cover - depends on pymunk internals
                self._fast = None
                self.set_velocity, self.pusher_handle = _set_body_velocity, pusher
                self.step = space.step

    def read(self) -> np.ndarray:
        """The current positions: a view of the batch buffer, overwritten by the next read."""
        if self._fast is not None:
            each_body, space, iterator, request, array = self._fast
            array.num = 0
            each_body(space, iterator, request)
            return self._view
        self._buffer.clear()
        pymunk.batch.get_space_bodies(self._space, _POSITION, self._buffer)
        return np.frombuffer(self._buffer.float_buf(), dtype=np.float64)[: self._n]


def _check_positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


def _check_int(name: str, value: int, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{name} must be an int >= {minimum}, got {value!r}")
