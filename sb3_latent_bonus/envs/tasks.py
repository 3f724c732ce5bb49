"""Tasks of the object-pusher family: the task distribution :math:`P_T` of the paper.

A task is the initial position of every object, of the pusher and of the goal. Tasks are
drawn from an integer task id with a small pure-Python generator (SplitMix64) and rejection
sampling that uses only additions, multiplications and comparisons, so the same id gives the
same task, bit for bit, on every machine and with every version of NumPy.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

Point = tuple[float, float]
Uniform = Callable[[float, float], float]

_MASK64 = (1 << 64) - 1
# Salt that separates the task stream from any other use of the same integer.
_TASK_SALT = 0x5B3_1A7E_4B0_0005
# New-task ids start here; prior-task ids are 0, 1, 2, ... below it.
NEW_TASK_ID_OFFSET = 1_000_000
#: Validation-task ids start here: new tasks that are neither prior tasks nor the reported new
#: tasks, for tuning (see :func:`validation_tasks`).
VALIDATION_TASK_ID_OFFSET = 2_000_000
_MAX_TASK_TRIES = 1000
_MAX_PLACEMENT_TRIES = 200


class SplitMix64:
    """A tiny, portable pseudo-random generator (Steele, Lea and Flood, 2014).

    Its output depends only on the seed, never on NumPy or the platform, which is what makes
    task ids reproducible everywhere.

    :param seed: any integer; it is reduced modulo :math:`2^{64}`.
    """

    def __init__(self, seed: int) -> None:
        self._state = seed & _MASK64

    def next_uint64(self) -> int:
        """Return the next 64-bit unsigned integer."""
        self._state = (self._state + 0x9E3779B97F4A7C15) & _MASK64
        z = self._state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
        return z ^ (z >> 31)

    def random(self) -> float:
        """Return a float in [0, 1) with 53 random bits (exact, no rounding)."""
        return (self.next_uint64() >> 11) * (1.0 / (1 << 53))

    def uniform(self, low: float, high: float) -> float:
        """Return a float in [low, high)."""
        return low + (high - low) * self.random()


@dataclass(frozen=True)
class PusherLayout:
    """Where each state factor lies in a pusher observation ``[o_0, ..., o_{n-1}, pusher, goal]``
    (each an (x, y) centre): the one definition every module reads.

    :param n_objects: number of objects.
    :param object_of_interest: index of the object that must reach the goal.

    >>> layout = PusherLayout(2)
    >>> layout.size, layout.interest, layout.pusher, layout.goal, layout.without_goal()
    (8, slice(0, 2, None), slice(4, 6, None), slice(6, 8, None), [0, 1, 2, 3, 4, 5])
    """

    n_objects: int = 7
    object_of_interest: int = 0

    @classmethod
    def from_obs_dim(cls, obs_dim: int, object_of_interest: int = 0) -> PusherLayout:
        """The layout of observations of size ``obs_dim`` (``2 * n_objects + 4``)."""
        if obs_dim < 6 or obs_dim % 2:
            raise ValueError(f"a pusher observation has 2 * n_objects + 4 entries, got obs_dim={obs_dim}")
        return cls((obs_dim - 4) // 2, object_of_interest)

    @property
    def size(self) -> int:
        """Entries in one observation."""
        return 2 * self.n_objects + 4

    def object(self, k: int) -> slice:
        """Object ``k``'s centre."""
        return slice(2 * k, 2 * k + 2)

    @property
    def interest(self) -> slice:
        """The object of interest's centre (the paper's oracle feature ``o_0``)."""
        return self.object(self.object_of_interest)

    @property
    def pusher(self) -> slice:
        """The pusher's centre."""
        return slice(2 * self.n_objects, 2 * self.n_objects + 2)

    @property
    def goal(self) -> slice:
        """The goal's centre (fixed within a task)."""
        return slice(2 * self.n_objects + 2, 2 * self.n_objects + 4)

    @property
    def positions(self) -> slice:
        """Everything that moves: the objects and the pusher."""
        return slice(0, 2 * self.n_objects + 2)

    def without_goal(self) -> list[int]:
        """Indices of every entry but the goal's (what the default encoder reads)."""
        return list(range(self.goal.start))

    def factors(self) -> dict[str, slice]:
        """Name -> slice of each factor: ``o_0 ... o_{n-1}``, ``pusher``, ``goal``."""
        out = {f"o_{k}": self.object(k) for k in range(self.n_objects)}
        out["pusher"] = self.pusher
        out["goal"] = self.goal
        return out

    def factor_indices(self) -> dict[str, list[int]]:
        """:meth:`factors` as index lists (what log manifests store)."""
        return {name: list(range(sl.start, sl.stop)) for name, sl in self.factors().items()}


@dataclass(frozen=True)
class PusherGeometry:
    """The sizes that decide where a valid task may place things.

    :param n_objects: number of circular objects (object ``object_of_interest`` is pushed).
    :param object_radius: radius of every object.
    :param pusher_radius: radius of the pusher.
    :param object_of_interest: index of the object that must reach the goal.
    :param goal_distance: (min, max) distance between the object of interest and the goal.
    :param pusher_distance: (min, max) distance between the pusher's centre and the object of
        interest's centre at the start of a task; min must keep the rims apart.
    :param goal_clearance: minimum gap between the goal and the rim of any other object.
    :param pusher_clearance: minimum gap between the pusher's rim and any object's rim, so the
        pusher never starts touching an object.
    :param object_gap: minimum gap between the rims of two objects.
    """

    n_objects: int = 7
    object_radius: float = 0.08
    pusher_radius: float = 0.05
    object_of_interest: int = 0
    goal_distance: tuple[float, float] = (0.4, 0.8)
    pusher_distance: tuple[float, float] = (0.2, 0.5)
    goal_clearance: float = 0.1
    pusher_clearance: float = 0.1
    object_gap: float = 0.02

    @property
    def object_bound(self) -> float:
        """Largest absolute coordinate of an object's centre inside the arena."""
        return 1.0 - self.object_radius

    @property
    def pusher_bound(self) -> float:
        """Largest absolute coordinate of the pusher's centre inside the arena."""
        return 1.0 - self.pusher_radius

    @property
    def layout(self) -> PusherLayout:
        """Where each factor lies in an observation."""
        return PusherLayout(self.n_objects, self.object_of_interest)


@dataclass(frozen=True)
class PusherTask:
    """One task of the family: initial positions and the goal.

    :param objects: centre of each object, ``objects[k] = (x, y)``.
    :param pusher: centre of the pusher.
    :param goal: the goal point, constant during an episode.
    :param task_id: the id it was drawn from, or ``None`` for a hand-made task.
    """

    objects: tuple[Point, ...]
    pusher: Point
    goal: Point
    task_id: int | None = None

    def validate(self, geometry: PusherGeometry) -> None:
        """Raise ``ValueError`` if this task is not a valid layout for ``geometry``.

        Checks what :func:`sample_task` guarantees except the goal distance, which hand-made
        tasks may choose freely: the right number of objects, everything inside the arena, no
        overlapping objects, and the pusher not overlapping any object.
        """
        if len(self.objects) != geometry.n_objects:
            raise ValueError(
                f"task has {len(self.objects)} objects but the env has n_objects="
                f"{geometry.n_objects}; pass a task with n_objects positions"
            )
        ob, pb = geometry.object_bound, geometry.pusher_bound
        for k, (x, y) in enumerate(self.objects):
            if abs(x) > ob or abs(y) > ob:
                raise ValueError(f"task object {k} at {(x, y)} is outside the arena (|x|,|y| <= {ob})")
        if abs(self.pusher[0]) > pb or abs(self.pusher[1]) > pb:
            raise ValueError(f"task pusher at {self.pusher} is outside the arena (|x|,|y| <= {pb})")
        if abs(self.goal[0]) > ob or abs(self.goal[1]) > ob:
            raise ValueError(f"task goal at {self.goal} is out of the object's reach (|x|,|y| <= {ob})")
        min_obj = (2 * geometry.object_radius) ** 2
        for i in range(len(self.objects)):
            for j in range(i):
                if _dist2(self.objects[i], self.objects[j]) < min_obj:
                    raise ValueError(f"task objects {j} and {i} overlap")
        min_pusher = (geometry.object_radius + geometry.pusher_radius) ** 2
        for k, obj in enumerate(self.objects):
            if _dist2(obj, self.pusher) < min_pusher:
                raise ValueError(f"task pusher overlaps object {k}")


@dataclass(frozen=True)
class TaskSplit:
    """Disjoint task ids: prior tasks (to learn the encoder) and new tasks (to evaluate).

    :param prior: ids of the prior tasks :math:`T_1 \\dots T_N`.
    :param new: ids of the held-out new tasks; never one of ``prior``.
    """

    prior: tuple[int, ...]
    new: tuple[int, ...]


def task_split(n_prior: int, n_new: int, offset: int = 0) -> TaskSplit:
    """Return ``n_prior`` prior-task ids and ``n_new`` held-out new-task ids.

    Prior ids are ``offset, offset + 1, ...`` and new ids are
    ``NEW_TASK_ID_OFFSET + offset, ...``; the two ranges never overlap because prior ids stay
    below :data:`NEW_TASK_ID_OFFSET`.

    :param n_prior: number of prior tasks (the paper's N).
    :param n_new: number of new tasks (the paper: 10).
    :param offset: shifts both ranges, to draw another disjoint split of the family.

    >>> task_split(3, 2)
    TaskSplit(prior=(0, 1, 2), new=(1000000, 1000001))
    """
    for name, value in (("n_prior", n_prior), ("n_new", n_new), ("offset", offset)):
        if value < 0:
            raise ValueError(f"{name} must be >= 0, got {value}")
    if offset + n_prior > NEW_TASK_ID_OFFSET:
        raise ValueError(
            f"offset + n_prior must be <= {NEW_TASK_ID_OFFSET} so prior and new ids stay "
            f"disjoint, got offset={offset}, n_prior={n_prior}"
        )
    if NEW_TASK_ID_OFFSET + offset + n_new > VALIDATION_TASK_ID_OFFSET:
        raise ValueError(
            f"offset + n_new must be <= {VALIDATION_TASK_ID_OFFSET - NEW_TASK_ID_OFFSET} so new ids stay below the "
            f"validation ids, got offset={offset}, n_new={n_new}"
        )
    prior = tuple(range(offset, offset + n_prior))
    new = tuple(range(NEW_TASK_ID_OFFSET + offset, NEW_TASK_ID_OFFSET + offset + n_new))
    return TaskSplit(prior=prior, new=new)


def validation_tasks(n: int, offset: int = 0) -> tuple[int, ...]:
    """``n`` validation-task ids: new tasks that are neither prior tasks nor the new tasks that
    :func:`task_split` reports, for tuning settings before they are run on the reported tasks.

    >>> validation_tasks(2)
    (2000000, 2000001)
    """
    if n < 0 or offset < 0:
        raise ValueError(f"n and offset must be >= 0, got n={n}, offset={offset}")
    return tuple(range(VALIDATION_TASK_ID_OFFSET + offset, VALIDATION_TASK_ID_OFFSET + offset + n))


def _dist2(a: Point, b: Point) -> float:
    dx = a[0] - b[0]
    dy = a[1] - b[1]
    return dx * dx + dy * dy


def _clear_of(p: Point, others: Sequence[Point], min_dist: float) -> bool:
    m2 = min_dist * min_dist
    return all(_dist2(p, q) >= m2 for q in others)


def _place(uniform: Uniform, bound: float, others: Sequence[Point], min_dist: float) -> Point | None:
    for _ in range(_MAX_PLACEMENT_TRIES):
        p = (uniform(-bound, bound), uniform(-bound, bound))
        if _clear_of(p, others, min_dist):
            return p
    return None


def _place_near(uniform: Uniform, bound: float, center: Point, distance: tuple[float, float]) -> Point | None:
    """A point inside ``[-bound, bound]^2`` at a distance in ``[min, max]`` of ``center``."""
    lo, hi = distance
    lo2, hi2 = lo * lo, hi * hi
    for _ in range(_MAX_PLACEMENT_TRIES):
        p = (center[0] + uniform(-hi, hi), center[1] + uniform(-hi, hi))
        if abs(p[0]) <= bound and abs(p[1]) <= bound and lo2 <= _dist2(p, center) <= hi2:
            return p
    return None


def place_distractors(
    geometry: PusherGeometry, uniform: Uniform, interest: Point, pusher: Point, goal: Point
) -> list[Point] | None:
    """Place every object but the object of interest, clear of each other and of the rest.

    Returns the positions of all ``n_objects`` objects (the object of interest at its index),
    or ``None`` if rejection sampling gave up.
    """
    r = geometry.object_radius
    placed: list[Point] = [interest]
    for _ in range(geometry.n_objects - 1):
        p = _place(uniform, geometry.object_bound, placed, 2 * r + geometry.object_gap)
        if p is None or not _clear_of(p, [goal], r + geometry.goal_clearance):
            return None
        if not _clear_of(p, [pusher], r + geometry.pusher_radius + geometry.pusher_clearance):
            return None
        placed.append(p)
    others = placed[1:]
    k = geometry.object_of_interest
    return [*others[:k], interest, *others[k:]]


def _try_task(geometry: PusherGeometry, uniform: Uniform) -> tuple[list[Point], Point, Point] | None:
    ob = geometry.object_bound
    interest = (uniform(-ob, ob), uniform(-ob, ob))
    goal = _place_near(uniform, ob, interest, geometry.goal_distance)
    if goal is None:
        return None
    pusher = _place_near(uniform, geometry.pusher_bound, interest, geometry.pusher_distance)
    if pusher is None:
        return None
    objects = place_distractors(geometry, uniform, interest, pusher, goal)
    if objects is None:
        return None
    return objects, pusher, goal


def sample_task(task_id: int, geometry: PusherGeometry | None = None) -> PusherTask:
    """Draw the task with id ``task_id`` from the family :math:`P_T`.

    Guarantees: no two objects overlap, everything lies inside the arena, the goal lies within
    ``geometry.goal_distance`` of the object of interest and clear of the other objects, and
    the pusher does not touch any object.

    :param task_id: a non-negative integer; see :func:`task_split` for disjoint sets of ids.
    :param geometry: sizes of the family; the default is the default environment's.
    """
    if isinstance(task_id, bool) or not isinstance(task_id, int) or task_id < 0:
        raise ValueError(f"task_id must be a non-negative int, got {task_id!r}")
    geometry = geometry or PusherGeometry()
    rng = SplitMix64(task_id ^ _TASK_SALT)
    for _ in range(_MAX_TASK_TRIES):
        found = _try_task(geometry, rng.uniform)
        if found is not None:
            objects, pusher, goal = found
            return PusherTask(objects=tuple(objects), pusher=pusher, goal=goal, task_id=task_id)
    raise ValueError(
        f"could not place {geometry.n_objects} objects of radius {geometry.object_radius} with "
        f"goal_distance={geometry.goal_distance}; reduce n_objects or object_radius"
    )


def check_fits(geometry: PusherGeometry) -> None:
    """Raise ``ValueError`` if the objects cannot reasonably fit in the arena.

    Random packing of discs stalls far below the densest packing; we refuse layouts whose
    discs (with their gaps) would cover more than 35% of the arena.
    """
    r = geometry.object_radius + geometry.object_gap / 2
    covered = geometry.n_objects * math.pi * r * r + math.pi * geometry.pusher_radius**2
    if covered > 0.35 * 4.0:
        raise ValueError(
            f"n_objects={geometry.n_objects} objects of object_radius={geometry.object_radius} "
            f"cover {covered / 4.0:.0%} of the arena (at most 35% fit); reduce n_objects or "
            "object_radius"
        )
