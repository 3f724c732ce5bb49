from __future__ import annotations

import itertools

import numpy as np
import pytest

from sb3_latent_bonus.envs.tasks import (
    NEW_TASK_ID_OFFSET,
    PusherGeometry,
    PusherTask,
    SplitMix64,
    check_fits,
    sample_task,
    task_split,
)


def _dist(a: tuple[float, float], b: tuple[float, float]) -> float:
    return ((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2) ** 0.5


def test_splitmix64_matches_the_reference_stream() -> None:
    # Reference values of SplitMix64 seeded with 0 (Vigna's splitmix64.c).
    rng = SplitMix64(0)
    assert rng.next_uint64() == 0xE220A8397B1DCDAF
    assert rng.next_uint64() == 0x6E789E6AA1B965F4
    assert 0.0 <= SplitMix64(1).random() < 1.0


def test_task_ids_give_the_same_task_everywhere() -> None:
    # Hard-coded: the same id must give this task on every machine and NumPy version.
    task = sample_task(0)
    assert task.task_id == 0
    assert task.goal == (-0.7526747506890228, -0.31028937870283446)
    assert task.pusher == (-0.21005037017795714, -0.5691792808223932)
    assert task.objects[0] == (-0.5310142117941616, -0.7692413338411295)
    assert sample_task(123456).goal == (0.7904321277079635, 0.14419888242915446)
    assert sample_task(7) == sample_task(7)
    assert sample_task(7) != sample_task(8)


@pytest.mark.parametrize("task_id", range(200))
def test_sampled_tasks_satisfy_the_family_constraints(task_id: int) -> None:
    g = PusherGeometry()
    task = sample_task(task_id, g)
    task.validate(g)  # inside the arena, no overlaps
    o = task.objects[g.object_of_interest]
    assert g.goal_distance[0] <= _dist(o, task.goal) <= g.goal_distance[1]
    assert g.pusher_distance[0] <= _dist(o, task.pusher) <= g.pusher_distance[1]
    touching = g.object_radius + g.pusher_radius
    for k, obj in enumerate(task.objects):
        assert _dist(obj, task.pusher) > touching
        if k != g.object_of_interest:
            assert _dist(obj, task.goal) >= g.object_radius + g.goal_clearance
    for a, b in itertools.combinations(task.objects, 2):
        assert _dist(a, b) >= 2 * g.object_radius + g.object_gap


def test_task_split_is_disjoint_and_reproducible() -> None:
    split = task_split(10, 10)
    assert split.prior == tuple(range(10))
    assert split.new == tuple(range(NEW_TASK_ID_OFFSET, NEW_TASK_ID_OFFSET + 10))
    assert not set(split.prior) & set(split.new)
    other = task_split(10, 10, offset=10)
    assert not set(other.prior) & set(split.prior)
    big = task_split(NEW_TASK_ID_OFFSET, 5)
    assert max(big.prior) < min(big.new)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_prior": -1, "n_new": 1}, "n_prior"),
        ({"n_prior": 1, "n_new": -2}, "n_new"),
        ({"n_prior": NEW_TASK_ID_OFFSET + 1, "n_new": 1}, "disjoint"),
    ],
)
def test_task_split_rejects_bad_sizes(kwargs: dict[str, int], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        task_split(**kwargs)


@pytest.mark.parametrize("bad", [-1, 1.5, True, "3"])
def test_sample_task_rejects_bad_ids(bad: object) -> None:
    with pytest.raises(ValueError, match="task_id"):
        sample_task(bad)  # type: ignore[arg-type]


def test_validate_names_what_is_wrong() -> None:
    g = PusherGeometry(n_objects=2)
    with pytest.raises(ValueError, match="n_objects"):
        PusherTask(objects=((0.0, 0.0),), pusher=(0.5, 0.5), goal=(0.3, 0.3)).validate(g)
    with pytest.raises(ValueError, match="objects 0 and 1 overlap"):
        PusherTask(objects=((0.0, 0.0), (0.1, 0.0)), pusher=(0.5, 0.5), goal=(0.3, 0.3)).validate(g)
    with pytest.raises(ValueError, match="outside the arena"):
        PusherTask(objects=((0.95, 0.0), (0.5, 0.0)), pusher=(0.5, 0.5), goal=(0.3, 0.3)).validate(g)
    with pytest.raises(ValueError, match="pusher overlaps object 1"):
        PusherTask(objects=((0.0, 0.0), (0.5, 0.0)), pusher=(0.55, 0.05), goal=(0.3, 0.3)).validate(g)


def test_check_fits_refuses_crowded_arenas() -> None:
    check_fits(PusherGeometry())
    with pytest.raises(ValueError, match="n_objects=60"):
        check_fits(PusherGeometry(n_objects=60, object_radius=0.1))


def test_the_layout_is_the_one_definition_of_the_observation() -> None:
    from sb3_latent_bonus.envs import ObjectPusherEnv, PusherLayout

    env = ObjectPusherEnv(task_id=0, n_objects=3, object_of_interest=1)
    layout = env.layout
    assert layout == PusherLayout(3, 1) and layout.size == env.observation_space.shape[0] == 10
    obs, _ = env.reset(seed=0)
    np.testing.assert_allclose(obs[layout.interest], env.task.objects[1], atol=1e-6)
    np.testing.assert_allclose(obs[layout.pusher], env.task.pusher, atol=1e-6)
    np.testing.assert_allclose(obs[layout.goal], env.task.goal, atol=1e-6)
    assert layout.factor_indices()["o_1"] == [2, 3] and layout.without_goal() == list(range(8))
    assert PusherLayout.from_obs_dim(18) == PusherLayout(7, 0)
    with pytest.raises(ValueError, match="obs_dim=7"):
        PusherLayout.from_obs_dim(7)


def test_validation_tasks_are_neither_prior_nor_reported_new_tasks() -> None:
    from sb3_latent_bonus.envs import VALIDATION_TASK_ID_OFFSET, task_split, validation_tasks

    val = validation_tasks(3, offset=5)
    assert val == (2_000_005, 2_000_006, 2_000_007) and min(val) >= VALIDATION_TASK_ID_OFFSET
    split = task_split(10, 10)
    assert not set(val) & (set(split.prior) | set(split.new))
    with pytest.raises(ValueError, match="below the validation ids"):
        task_split(0, 10, offset=999_995)
