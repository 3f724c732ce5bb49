from __future__ import annotations

import subprocess
import sys
import warnings
from collections.abc import Iterator
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from sb3_latent_bonus import ENV_ID
from sb3_latent_bonus.envs import ObjectPusherEnv, PusherTask, goal_reward, sample_task
from sb3_latent_bonus.envs.object_pusher import _FastBodies

# o_0 at the origin, goal 0.05 to its right, the pusher 0.3 to its left, two far objects.
HAND_TASK = PusherTask(
    objects=((0.0, 0.0), (0.6, 0.6), (-0.6, 0.6)),
    pusher=(-0.3, 0.0),
    goal=(0.05, 0.0),
)


def _hand_env(**kwargs: Any) -> ObjectPusherEnv:
    return ObjectPusherEnv(task=HAND_TASK, n_objects=3, **kwargs)


def _rollout(env: gym.Env, seed: int, steps: int) -> np.ndarray:
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs]
    for _ in range(steps):
        obs, *_ = env.step(env.action_space.sample())
        out.append(obs)
    return np.array(out)


def test_gymnasium_and_sb3_checkers_pass_without_warnings() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(gym.make(ENV_ID, render_mode="rgb_array").unwrapped)
        sb3_check_env(gym.make(ENV_ID).unwrapped, warn=True)
        gym_check_env(gym.make(ENV_ID, randomize_distractors=True, reset_noise=0.02).unwrapped)


def test_spaces_and_registration() -> None:
    env = gym.make(ENV_ID)
    assert env.observation_space == gym.spaces.Box(-1, 1, (18,), np.float32)
    assert env.action_space == gym.spaces.Box(-1, 1, (2,), np.float32)
    assert env.spec is not None and env.spec.max_episode_steps == 100
    env.reset(seed=0)
    for t in range(100):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert not terminated
        assert truncated == (t == 99)


def test_env_id_with_module_prefix_imports_the_package() -> None:
    code = (
        "import gymnasium as gym; "
        "e = gym.make('sb3_latent_bonus:sb3_latent_bonus/ObjectPusher-v0'); "
        "print(e.reset(seed=0)[0].shape)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "(18,)"


@pytest.mark.parametrize("kwargs", [{}, {"randomize_distractors": True, "reset_noise": 0.03}])
def test_same_seed_gives_the_same_trajectory(kwargs: dict[str, Any]) -> None:
    a = _rollout(ObjectPusherEnv(task_id=3, **kwargs), seed=11, steps=300)
    b = _rollout(ObjectPusherEnv(task_id=3, **kwargs), seed=11, steps=300)
    np.testing.assert_array_equal(a, b)


def test_reset_returns_the_task_configuration() -> None:
    env = ObjectPusherEnv(task_id=5)
    task = sample_task(5)
    expected = np.array([*np.ravel(task.objects), *task.pusher, *task.goal], dtype=np.float32)
    for seed in (0, 1):
        obs, info = env.reset(seed=seed)
        np.testing.assert_array_equal(obs, expected)
    assert info["distance"] == pytest.approx(np.hypot(*np.subtract(task.objects[0], task.goal)))


def test_reset_options_switch_the_task() -> None:
    env = ObjectPusherEnv(task_id=0)
    obs, _ = env.reset(options={"task_id": 9})
    assert env.task == sample_task(9)
    np.testing.assert_array_equal(obs[-2:], np.float32(sample_task(9).goal))
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"goal": (0, 0)})


@pytest.mark.parametrize(
    ("reward_type", "expected"),
    [("linear", 0.5), ("paper", 0.05**2), ("binary", 1.0)],
)
def test_reward_formula_at_hand_placed_positions(reward_type: str, expected: float) -> None:
    env = _hand_env(reward_type=reward_type)
    _, info = env.reset(seed=0)
    assert info["distance"] == pytest.approx(0.05)
    _, reward, _, _, info = env.step(np.zeros(2, dtype=np.float32))
    assert reward == pytest.approx(expected, rel=1e-12)
    assert info["is_success"] is True
    assert goal_reward(0.1, 0.1, reward_type) == 0.0  # the circle is open
    assert goal_reward(0.3, 0.1, reward_type) == 0.0


def test_default_reward_grows_as_the_object_nears_the_goal() -> None:
    values = [goal_reward(d, 0.1, "linear") for d in (0.09, 0.05, 0.01, 0.0)]
    assert values == sorted(values) and values[-1] == 1.0
    assert goal_reward(0.09, 0.1, "paper") > goal_reward(0.01, 0.1, "paper")  # the paper's literal form


def test_nothing_moves_without_contact() -> None:
    env = _hand_env()
    obs0, _ = env.reset(seed=0)
    for _ in range(50):
        obs, *_ = env.step(np.zeros(2, dtype=np.float32))
    np.testing.assert_array_equal(obs, obs0)


def test_pusher_moves_as_commanded_and_stops_at_walls() -> None:
    env = _hand_env()
    env.reset(seed=0)
    obs, *_ = env.step(np.array([0.0, 1.0], dtype=np.float32))
    assert obs[6] == pytest.approx(-0.3, abs=1e-7)
    assert obs[7] == pytest.approx(0.02, abs=1e-7)  # pusher_speed 1 * dt 0.02
    obs, *_ = env.step(np.array([0.0, 5.0], dtype=np.float32))  # clipped to 1
    assert obs[7] == pytest.approx(0.04, abs=1e-7)
    for _ in range(200):
        obs, *_ = env.step(np.array([0.0, 1.0], dtype=np.float32))
    assert obs[7] == pytest.approx(0.95, abs=1e-6)  # 1 - pusher_radius


def test_pusher_pushes_the_object_it_touches() -> None:
    env = _hand_env()
    obs0, _ = env.reset(seed=0)
    for _ in range(30):
        obs, *_ = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert obs[0] > 0.15  # o_0 pushed right, onto and past the goal
    assert abs(obs[1]) < 0.02
    np.testing.assert_array_equal(obs[2:6], obs0[2:6])  # untouched objects never moved


def test_objects_squeezed_against_a_wall_stay_inside() -> None:
    task = PusherTask(objects=((0.85, 0.0), (0.0, 0.6), (-0.6, 0.6)), pusher=(0.6, 0.0), goal=(0.5, -0.5))
    env = ObjectPusherEnv(task=task, n_objects=3)
    env.reset(seed=0)
    for _ in range(100):
        obs, *_ = env.step(np.array([1.0, 0.0], dtype=np.float32))
        assert abs(obs[0]) <= 0.92 + 1e-7
    assert obs[0] == pytest.approx(0.92, abs=1e-6)  # held at the wall
    assert obs[6] == pytest.approx(0.92 - 0.13, abs=2e-3)  # the pusher is blocked by it
    assert env.observation_space.contains(obs)


def test_no_object_leaves_the_arena_in_10k_random_steps() -> None:
    env = gym.make(ENV_ID, task_id=2)
    env.reset(seed=0)
    env.action_space.seed(0)
    bound = 1.0 - 0.08
    for _ in range(10_000):
        obs, _, _, truncated, _ = env.step(env.action_space.sample())
        assert np.abs(obs[:14]).max() <= bound + 1e-6
        assert env.observation_space.contains(obs)
        if truncated:
            env.reset()


def test_randomized_distractors_keep_the_task_and_move_the_rest() -> None:
    env = ObjectPusherEnv(task_id=4, randomize_distractors=True)
    task = sample_task(4)
    first, _ = env.reset(seed=0)
    second, _ = env.reset()
    for obs in (first, second):
        np.testing.assert_array_equal(obs[:2], np.float32(task.objects[0]))
        np.testing.assert_array_equal(obs[14:], np.float32([*task.pusher, *task.goal]))
        objects = obs[:14].reshape(7, 2)
        gaps = np.linalg.norm(objects[:, None] - objects[None], axis=-1) + np.eye(7)
        assert gaps.min() >= 0.16
    assert not np.allclose(first[2:14], second[2:14])


def test_other_object_of_interest_is_rewarded() -> None:
    env = ObjectPusherEnv(object_of_interest=3, task_id=1)
    obs, info = env.reset(seed=0)
    assert info["distance"] == pytest.approx(float(np.hypot(*(obs[6:8] - obs[16:18]))), abs=1e-6)
    assert env.task.goal == sample_task(1, env.geometry).goal


def test_fast_and_public_position_reads_agree() -> None:
    env = ObjectPusherEnv(task_id=1)
    env.reset(seed=0)
    for _ in range(20):
        env.step(np.array([0.7, -0.4], dtype=np.float32))
    assert env._space is not None and env._pusher is not None
    fast = _FastBodies(env._space, env._pusher, 16, fast=True).read().copy()
    slow = _FastBodies(env._space, env._pusher, 16, fast=False).read().copy()
    np.testing.assert_array_equal(fast, slow)
    np.testing.assert_array_equal(fast, np.ravel([b.position for b in [*env._objects, env._pusher]]))


def test_render_shows_green_object_and_red_goal() -> None:
    env = _hand_env(render_mode="rgb_array", render_size=101)
    env.reset(seed=0)
    frame = env.render()
    assert frame is not None and frame.shape == (101, 101, 3) and frame.dtype == np.uint8
    centre = frame[50, 50]  # o_0 at the origin
    assert centre[1] > 150 and centre[0] < 100  # green
    gx = round((0.05 + 1) * 50)
    goal_pixel = frame[50, gx + 4]  # inside the red square, right of the object
    assert goal_pixel[0] > 200 and goal_pixel[1] < 80


def test_step_before_reset_raises() -> None:
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        ObjectPusherEnv().step(np.zeros(2, dtype=np.float32))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"object_radius": -0.1}, "object_radius"),
        ({"pusher_radius": 0.0}, "pusher_radius"),
        ({"delta": 0.0}, "delta"),
        ({"delta": -1.0}, "delta"),
        ({"object_of_interest": 7}, "object_of_interest"),
        ({"object_of_interest": -1}, "object_of_interest"),
        ({"n_objects": 80}, "n_objects"),
        ({"n_objects": 0}, "n_objects"),
        ({"reward_type": "dense"}, "reward_type"),
        ({"damping": 0.0}, "damping"),
        ({"friction": -1.0}, "friction"),
        ({"substeps": 0}, "substeps"),
        ({"pusher_speed": float("nan")}, "pusher_speed"),
        ({"goal_distance": (0.8, 0.4)}, "goal_distance"),
        ({"pusher_distance": (0.1, 0.5)}, "pusher_distance"),
        ({"reset_noise": -0.1}, "reset_noise"),
        ({"render_mode": "human"}, "render_mode"),
        ({"task": "task 3"}, "task must be a PusherTask"),
        ({"task": HAND_TASK}, "n_objects"),
    ],
)
def test_bad_kwargs_name_the_parameter(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        ObjectPusherEnv(**kwargs)


def test_stepping_the_c_space_directly_gives_pymunks_own_steps() -> None:
    """The fast path calls cpSpaceStep itself; Space.step must give the very same trajectory,
    wall contacts and their callbacks included (actions push towards a corner)."""
    fast, slow = ObjectPusherEnv(task_id=3), ObjectPusherEnv(task_id=3)
    rng = np.random.default_rng(0)
    for episode in range(3):
        a, _ = fast.reset(seed=episode)
        b, _ = slow.reset(seed=episode)
        slow._space_step = slow._space.step  # pymunk's public step
        for _ in range(300):
            action = np.clip(rng.normal(0.6, 0.5, 2), -1, 1).astype(np.float32)
            a, ra, *_ = fast.step(action)
            b, rb, *_ = slow.step(action)
            np.testing.assert_array_equal(a, b)
            assert ra == rb
        assert fast._wall_contacts == slow._wall_contacts


@pytest.fixture
def _no_automatic_full_collections() -> Iterator[None]:
    """A process that never runs a full collection on its own (as a SubprocVecEnv worker
    that imported torch may not)."""
    import gc

    saved = gc.get_threshold()
    gc.set_threshold(10**9, 10**9, 10**9)
    try:
        yield
    finally:
        gc.set_threshold(*saved)


@pytest.mark.usefixtures("_no_automatic_full_collections")
def test_old_episodes_spaces_are_freed_where_no_full_collection_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    import gc
    import weakref

    from sb3_latent_bonus.envs import object_pusher

    monkeypatch.setattr(object_pusher, "GC_EVERY_RESETS", 4)
    env = ObjectPusherEnv(task_id=3)
    env.reset(seed=0)
    first = weakref.ref(env._space)
    full = gc.get_stats()[2]["collections"]
    for _ in range(2):
        env.reset()
    assert first() is not None  # pymunk's cycles: nothing frees it yet
    for _ in range(2):
        env.reset()
    assert first() is None and gc.get_stats()[2]["collections"] == full + 1  # the env's collection
    gc.collect()  # one the process ran: the env's next check sees it and runs none
    for _ in range(4):
        env.reset()
    assert gc.get_stats()[2]["collections"] == full + 2
