"""PusherVecEnv: the same VecEnv semantics as make_vec_env's DummyVecEnv + Monitor + TimeLimit."""

from __future__ import annotations

import warnings
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.wrappers import TimeLimit
from sb3_contrib import TRPO
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecCheckNan, VecEnv, VecMonitor, VecNormalize
from stable_baselines3.common.vec_env.base_vec_env import tile_images

import sb3_latent_bonus
from sb3_latent_bonus import ENV_ID, VAERetrainCallback, VecLatentEntropyBonus
from sb3_latent_bonus.data import RolloutLogger, load_task_log, read_manifest
from sb3_latent_bonus.envs import ObjectPusherEnv, PusherTask, sample_task, vector
from sb3_latent_bonus.envs.vector import PusherVecEnv, make_pusher_vec_env

# o_0 0.05 from the goal (reward 0.5 per step while nothing moves), the pusher 0.3 to its left.
NEAR_GOAL = PusherTask(objects=((0.0, 0.0), (0.6, 0.6), (-0.6, 0.6)), pusher=(-0.3, 0.0), goal=(0.05, 0.0))
NEAR_KW: dict[str, Any] = {"task": NEAR_GOAL, "n_objects": 3}


def _random_actions(steps: int, n_envs: int, seed: int = 0) -> np.ndarray:
    # A little beyond the action box, so clipping is exercised too.
    return np.random.default_rng(seed).uniform(-1.2, 1.2, (steps, n_envs, 2)).astype(np.float32)


def _assert_infos_equal(fast: list[dict[str, Any]], ref: list[dict[str, Any]]) -> int:
    """Same keys in the same order and the same values, except Monitor's wall-clock "t"."""
    episodes = 0
    assert len(fast) == len(ref)
    for a, b in zip(fast, ref, strict=True):
        assert list(a) == list(b)
        for key in a:
            if key == "terminal_observation":
                assert a[key].dtype == b[key].dtype
                np.testing.assert_array_equal(a[key], b[key])
            elif key == "episode":
                assert list(a[key]) == list(b[key]) == ["r", "l", "t"]
                assert (a[key]["r"], a[key]["l"]) == (b[key]["r"], b[key]["l"])
                assert type(a[key]["r"]) is type(b[key]["r"]) is float
                assert type(a[key]["l"]) is type(b[key]["l"]) is int
                episodes += 1
            else:
                assert a[key] == b[key]
                assert type(a[key]) is type(b[key])
    return episodes


def _assert_same_rollout(fast: VecEnv, ref: VecEnv, actions: np.ndarray, raw: bool = True) -> tuple[int, float]:
    """Step both VecEnvs with ``actions``; assert identical results; return (episodes, return sum).

    ``raw=False`` for VecEnv wrappers that change dtypes (VecNormalize's rewards are float64).
    """
    episodes, returns = 0, 0.0
    for act in actions:
        obs_a, rew_a, done_a, info_a = fast.step(act)
        obs_b, rew_b, done_b, info_b = ref.step(act)
        assert obs_a.dtype == obs_b.dtype and obs_a.shape == obs_b.shape
        np.testing.assert_array_equal(obs_a, obs_b)
        assert rew_a.dtype == rew_b.dtype
        if raw:
            assert obs_a.dtype == rew_a.dtype == np.float32
        np.testing.assert_array_equal(rew_a, rew_b)
        assert done_a.dtype == done_b.dtype == np.bool_
        np.testing.assert_array_equal(done_a, done_b)
        episodes += _assert_infos_equal(info_a, info_b)
        returns += sum(info["episode"]["r"] for info in info_a if "episode" in info)
        assert fast.reset_infos == ref.reset_infos
    return episodes, returns


# ------------------------------------------------------------------ equivalence


@pytest.mark.parametrize(
    ("env_kwargs", "max_episode_steps", "steps", "expected_episodes"),
    [
        ({"task_id": 1_000_000}, 100, 260, 8),
        ({"task_id": 1_000_000, "randomize_distractors": True, "reset_noise": 0.05}, 100, 260, 8),
        ({**NEAR_KW, "reset_noise": 0.05}, 100, 260, 8),
        ({**NEAR_KW, "randomize_distractors": True, "reset_noise": 0.05}, 30, 100, 12),
    ],
    ids=["task", "randomized", "rewarded", "short-episodes"],
)
def test_identical_to_make_vec_env(
    env_kwargs: dict[str, Any], max_episode_steps: int, steps: int, expected_episodes: int
) -> None:
    fast = PusherVecEnv(4, env_kwargs=env_kwargs, max_episode_steps=max_episode_steps, seed=3)
    # make_vec_env's gym.make takes max_episode_steps among the env kwargs.
    ref_kwargs = env_kwargs if max_episode_steps == 100 else {**env_kwargs, "max_episode_steps": max_episode_steps}
    ref = make_vec_env(ENV_ID, n_envs=4, seed=3, env_kwargs=ref_kwargs)
    assert isinstance(ref, DummyVecEnv)
    np.testing.assert_array_equal(fast.reset(), ref.reset())
    assert fast.reset_infos == ref.reset_infos and len(fast.reset_infos) == 4
    episodes, returns = _assert_same_rollout(fast, ref, _random_actions(steps, 4))
    assert episodes == expected_episodes
    if "task" in env_kwargs:
        assert returns > 0  # the rewarded cases really compare non-zero returns
    # A later explicit seed and reset, then more steps: still identical.
    assert fast.seed(11) == ref.seed(11) == [11, 12, 13, 14]
    np.testing.assert_array_equal(fast.reset(), ref.reset())
    _assert_same_rollout(fast, ref, _random_actions(40, 4, seed=1))
    # The action spaces are seeded as make_vec_env seeds them: env i with seed + i.
    np.testing.assert_array_equal(fast.action_space.sample(), ref.action_space.sample())
    for a, b in zip(fast.get_attr("action_space"), ref.get_attr("action_space"), strict=True):
        np.testing.assert_array_equal(a.sample(), b.sample())


def test_seed_none_draws_from_numpys_global_generator_like_make_vec_env() -> None:
    kwargs = {"task_id": 7, "randomize_distractors": True, "reset_noise": 0.05}
    np.random.seed(123)  # noqa: NPY002  (the legacy global generator is what is tested)
    fast = PusherVecEnv(3, env_kwargs=kwargs)
    np.random.seed(123)  # noqa: NPY002
    ref = make_vec_env(ENV_ID, n_envs=3, env_kwargs=kwargs)
    assert fast._seeds == ref._seeds
    assert fast._seeds[1] == fast._seeds[0] + 1 and fast._seeds[2] == fast._seeds[0] + 2
    np.testing.assert_array_equal(fast.reset(), ref.reset())
    _assert_same_rollout(fast, ref, _random_actions(110, 3))


class _Terminating(ObjectPusherEnv):
    """Terminates episode k at its step [3, never, 4][k % 3]."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.episode, self.t = -1, 0

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        self.episode, self.t = self.episode + 1, 0
        return super().reset(**kwargs)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, _, truncated, info = super().step(action)
        self.t += 1
        return obs, reward, self.t == [3, -1, 4][self.episode % 3], truncated, info


@pytest.mark.parametrize("max_episode_steps", [4, 5])
def test_termination_matches_dummy_vec_env_with_monitor_and_time_limit(
    monkeypatch: pytest.MonkeyPatch, max_episode_steps: int
) -> None:
    monkeypatch.setattr(vector, "ObjectPusherEnv", _Terminating)
    fast = PusherVecEnv(2, env_kwargs=NEAR_KW, max_episode_steps=max_episode_steps, seed=0)
    ref = DummyVecEnv([lambda: Monitor(TimeLimit(_Terminating(**NEAR_KW), max_episode_steps)) for _ in range(2)])
    ref.seed(0)
    np.testing.assert_array_equal(fast.reset(), ref.reset())
    episodes, lengths, truncations = 0, [], []
    for act in _random_actions(3 + max_episode_steps + 4, 2):
        ref_step = ref.step(act)
        obs, rewards, dones, infos = fast.step(act)
        np.testing.assert_array_equal(obs, ref_step[0])
        np.testing.assert_array_equal(rewards, ref_step[1])
        np.testing.assert_array_equal(dones, ref_step[2])
        episodes += _assert_infos_equal(infos, ref_step[3])
        if dones[0]:
            lengths.append(infos[0]["episode"]["l"])
            truncations.append(infos[0]["TimeLimit.truncated"])
        else:
            assert infos[0]["TimeLimit.truncated"] is False
    # Episode 0 terminates at 3, episode 1 is truncated, episode 2 terminates at 4: at the time
    # limit itself when max_episode_steps == 4, and then it is terminated, not "TimeLimit.truncated".
    assert lengths == [3, max_episode_steps, 4]
    assert truncations == [False, True, False]
    assert episodes == 2 * 3


# ------------------------------------------------------------------ VecEnv API


def test_spaces_attributes_and_spec() -> None:
    venv = PusherVecEnv(3, env_kwargs={"task_id": 4})
    assert vector.ENV_ID == sb3_latent_bonus.ENV_ID
    assert venv.num_envs == 3
    assert venv.observation_space == gym.spaces.Box(-1, 1, (18,), np.float32)
    assert venv.action_space == gym.spaces.Box(-1, 1, (2,), np.float32)
    assert venv.action_space is venv.envs[0].action_space  # as in DummyVecEnv
    assert [type(env) for env in venv.envs] == [ObjectPusherEnv] * 3
    assert len({id(env) for env in venv.envs}) == 3
    assert venv.render_mode is None
    assert venv.metadata == {"render_modes": ["rgb_array"], "render_fps": 50}
    spec = venv.get_attr("spec")[0]
    assert (spec.id, spec.max_episode_steps, spec.kwargs) == (ENV_ID, 100, {"task_id": 4})
    assert gym.make(spec).spec.max_episode_steps == 100
    assert venv.get_attr("task") == [sample_task(4)] * 3
    assert PusherVecEnv(1, max_episode_steps=7).get_attr("spec")[0].max_episode_steps == 7


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_envs": 0}, "n_envs must be an int >= 1, got 0"),
        ({"n_envs": -2}, "n_envs must be an int >= 1, got -2"),
        ({"n_envs": 2.0}, "n_envs must be an int >= 1, got 2.0"),
        ({"n_envs": True}, "n_envs must be an int >= 1, got True"),
        ({"n_envs": 2, "max_episode_steps": 0}, "max_episode_steps must be an int >= 1, got 0"),
        ({"n_envs": 2, "max_episode_steps": "100"}, "max_episode_steps must be an int >= 1, got '100'"),
        ({"n_envs": 2, "max_episode_steps": 10.5}, "max_episode_steps must be an int >= 1, got 10.5"),
        (
            {"n_envs": 2, "env_kwargs": {"max_episode_steps": 50}},
            r"pass it as PusherVecEnv\(max_episode_steps=\.\.\.\)",
        ),
        ({"n_envs": 2, "env_kwargs": [("task_id", 1)]}, "env_kwargs must be a dict or None, got list"),
        ({"n_envs": 2, "seed": "3"}, "seed must be an int or None, got '3'"),
        ({"n_envs": 2, "seed": 1.5}, "seed must be an int or None, got 1.5"),
        ({"n_envs": 2, "env_kwargs": {"delta": -1.0}}, "delta must be a finite number > 0"),
    ],
)
def test_bad_arguments_raise_value_errors_that_name_them(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        PusherVecEnv(**kwargs)


def test_step_shapes_and_types_like_sb3s_vec_env_tests() -> None:
    venv = PusherVecEnv(3, max_episode_steps=5, seed=0)
    obs = venv.reset()
    assert isinstance(obs, np.ndarray) and obs.shape == (3, 18) and obs.dtype == np.float32
    assert len(venv.reset_infos) == 3
    assert [sorted(info) for info in venv.reset_infos] == [["distance", "is_success"]] * 3
    prev = obs
    for t in range(1, 6):
        obs, rewards, dones, infos = venv.step(np.stack([venv.action_space.sample() for _ in range(3)]))
        assert (obs.shape, rewards.shape, dones.shape, len(infos)) == ((3, 18), (3,), (3,), 3)
        assert [venv.observation_space.contains(o) for o in obs] == [True] * 3
        assert dones.tolist() == [t == 5] * 3
        for i, info in enumerate(infos):
            if t < 5:
                assert list(info) == ["distance", "is_success", "TimeLimit.truncated"]
                assert info["TimeLimit.truncated"] is False
                assert not np.array_equal(obs[i], prev[i])  # random actions move the pusher
            else:
                assert list(info) == [
                    "distance",
                    "is_success",
                    "episode",
                    "TimeLimit.truncated",
                    "terminal_observation",
                ]
                assert info["TimeLimit.truncated"] is True
        prev = obs
    # The arrays returned are fresh: writing into them changes nothing inside.
    kept = obs.copy()
    obs[:] = 0
    np.testing.assert_array_equal(venv.get_attr("_obs")[0].astype(np.float32), kept[0])


def test_auto_reset_terminal_observation_and_monitor_episode_info() -> None:
    venv = PusherVecEnv(2, env_kwargs=NEAR_KW, max_episode_steps=5, seed=0)
    ref = ObjectPusherEnv(**NEAR_KW)
    first_ref, _ = ref.reset(seed=1)  # env 1 got seed 0 + 1
    first = venv.reset()
    np.testing.assert_array_equal(first[1], first_ref)
    actions = _random_actions(5, 2)
    ref_rewards, ref_info = [], {}
    for act in actions:
        ref_obs, reward, _, _, ref_info = ref.step(act[1])
        ref_rewards.append(float(reward))
        obs, rewards, dones, infos = venv.step(act)
        assert rewards[1] == np.float32(reward)
    assert ref_rewards[0] > 0
    np.testing.assert_array_equal(dones, [True, True])
    info = infos[1]
    np.testing.assert_array_equal(info["terminal_observation"], ref_obs)
    assert (info["distance"], info["is_success"]) == (ref_info["distance"], ref_info["is_success"])
    assert info["TimeLimit.truncated"] is True
    assert (info["episode"]["r"], info["episode"]["l"]) == (round(sum(ref_rewards), 6), 5)
    assert 0 <= info["episode"]["t"] == round(info["episode"]["t"], 6) < 60
    # The observation returned is the next episode's first (no noise: the task's layout).
    np.testing.assert_array_equal(obs[1], first[1])
    assert venv.reset_infos[1] == ref.reset()[1]
    # The next episode starts counting afresh.
    assert venv.step(actions[0])[2].tolist() == [False, False]


def test_seed_returns_the_seeds_and_applies_them_at_the_next_reset_only() -> None:
    kwargs = {"task_id": 2, "randomize_distractors": True, "reset_noise": 0.05}
    venv = PusherVecEnv(3, env_kwargs=kwargs)
    assert venv.seed(5) == [5, 6, 7]
    refs = [ObjectPusherEnv(**kwargs) for _ in range(3)]
    first = venv.reset()
    np.testing.assert_array_equal(first, np.stack([env.reset(seed=5 + i)[0] for i, env in enumerate(refs)]))
    assert venv._seeds == [None, None, None]
    second = venv.reset()  # not seeded again: the generators go on
    np.testing.assert_array_equal(second, np.stack([env.reset()[0] for env in refs]))
    assert not np.array_equal(first, second)
    drawn = venv.seed()
    assert [type(s) for s in drawn] == [int] * 3 and drawn == [drawn[0], drawn[0] + 1, drawn[0] + 2]
    # The constructor's seed is make_vec_env's: seed + i at the first reset.
    np.testing.assert_array_equal(PusherVecEnv(3, env_kwargs=kwargs, seed=5).reset(), first)


def test_set_options_apply_at_the_next_reset_only_as_in_dummy_vec_env() -> None:
    fast = PusherVecEnv(2, env_kwargs={"task_id": 1}, seed=0)
    ref = make_vec_env(ENV_ID, n_envs=2, seed=0, env_kwargs={"task_id": 1})
    for venv in (fast, ref):
        venv.reset()
        venv.set_options({"task_id": 5})
    np.testing.assert_array_equal(fast.reset(), ref.reset())
    np.testing.assert_array_equal(fast.reset_infos, ref.reset_infos)
    assert fast.get_attr("task") == [sample_task(5)] * 2
    np.testing.assert_array_equal(fast.reset()[0], ObjectPusherEnv(task_id=5).reset()[0])
    # Used once: a task set afterwards survives the next reset.
    fast.env_method("set_task", task_id=8)
    fast.reset()
    assert fast.get_attr("task") == [sample_task(8)] * 2
    # One dict per env; an empty one passes no options.
    fast.set_options([{"task_id": 3}, {}])
    fast.reset()
    assert fast.get_attr("task") == [sample_task(3), sample_task(8)]
    # Not passed at an auto-reset either.
    short = PusherVecEnv(1, env_kwargs={"task_id": 1}, max_episode_steps=2, seed=0)
    short.reset()
    short.set_options({"task_id": 5})
    short.step(np.zeros((1, 2), np.float32))
    _, _, dones, _ = short.step(np.zeros((1, 2), np.float32))
    assert dones.tolist() == [True]
    assert short.get_attr("task") == [sample_task(1)]
    fast.set_options({"bogus": 1})
    with pytest.raises(ValueError, match=r"unknown reset options \['bogus'\]"):
        fast.reset()


def test_stepping_before_reset_raises_as_monitor_does() -> None:
    zeros = np.zeros((2, 2), np.float32)
    with pytest.raises(RuntimeError, match="Tried to step environment that needs reset"):
        make_vec_env(ENV_ID, n_envs=2).step(zeros)
    with pytest.raises(RuntimeError, match="Tried to step environment that needs reset"):
        PusherVecEnv(2).step(zeros)
    with pytest.raises(RuntimeError, match=r"step_wait\(\) called without step_async\(actions\)"):
        PusherVecEnv(1).step_wait()


def test_get_attr_set_attr_with_indices_reach_the_arenas() -> None:
    venv = PusherVecEnv(3, env_kwargs=NEAR_KW, seed=0)
    assert venv.set_attr("delta", 0.04, indices=[0, -1]) is None
    assert venv.get_attr("delta") == [0.04, 0.1, 0.04]
    assert venv.get_attr("delta", indices=1) == [0.1]
    assert venv.get_attr("delta", indices=[0, 2]) == [0.04, 0.04]
    assert [env.delta for env in venv.envs] == [0.04, 0.1, 0.04]
    venv.reset()
    _, rewards, _, infos = venv.step(np.zeros((3, 2), np.float32))
    # o_0 is 0.05 from the goal: outside the rewarded circle of radius 0.04 only.
    expected = np.float32(1 - infos[1]["distance"] / 0.1)
    np.testing.assert_array_equal(rewards, np.array([0.0, expected, 0.0], np.float32))
    assert expected > 0.4
    # A DummyVecEnv sets the attribute on the outer Monitor wrapper, which the env never reads.
    ref = make_vec_env(ENV_ID, n_envs=2, env_kwargs=NEAR_KW)
    ref.set_attr("delta", 0.04, indices=0)
    assert ref.get_attr("delta") == [0.04, 0.1]
    ref.reset()
    ref_rewards = ref.step(np.zeros((2, 2), np.float32))[1]
    assert ref_rewards[0] == ref_rewards[1] == expected
    assert venv.has_attr("delta") is True and venv.has_attr("no_such_attr") is False
    with pytest.raises(AttributeError, match="no_such_attr"):
        venv.get_attr("no_such_attr")


def test_env_method_with_indices() -> None:
    venv = PusherVecEnv(3, seed=0)
    assert venv.env_method("set_task", task_id=5, indices=[0, 2]) == [None, None]
    assert venv.get_attr("task") == [sample_task(5), sample_task(0), sample_task(5)]
    obs = venv.reset()
    np.testing.assert_array_equal(obs[0], ObjectPusherEnv(task_id=5).reset()[0])
    np.testing.assert_array_equal(obs[1], ObjectPusherEnv(task_id=0).reset()[0])
    factors = venv.env_method("observation_factors", 2, indices=[1])
    assert factors == [{"o_0": slice(0, 2), "o_1": slice(2, 4), "pusher": slice(4, 6), "goal": slice(6, 8)}]
    with pytest.raises(TypeError, match="set_task"):
        venv.env_method("set_task", bogus=1)


def test_env_method_reset_and_step_keep_the_episode_bookkeeping_like_dummy_vec_env() -> None:
    kwargs = {**NEAR_KW, "randomize_distractors": True, "reset_noise": 0.05}
    fast = PusherVecEnv(3, env_kwargs=kwargs, max_episode_steps=4, seed=0)
    ref = make_vec_env(ENV_ID, n_envs=3, seed=0, env_kwargs={**kwargs, "max_episode_steps": 4})
    np.testing.assert_array_equal(fast.reset(), ref.reset())
    actions = _random_actions(8, 3)
    _assert_same_rollout(fast, ref, actions[:2])
    # Restart env 0's episode through env_method: its time limit and return start again.
    resets = fast.env_method("reset", seed=9, indices=0), ref.env_method("reset", seed=9, indices=0)
    np.testing.assert_array_equal(resets[0][0][0], resets[1][0][0])
    assert resets[0][0][1] == resets[1][0][1]
    np.testing.assert_array_equal(resets[0][0][0], ObjectPusherEnv(**kwargs).reset(seed=9)[0])
    # One step of env 1 outside step(): it counts towards env 1's episode, as in DummyVecEnv.
    steps = fast.env_method("step", actions[2, 1], indices=[1]), ref.env_method("step", actions[2, 1], indices=[1])
    np.testing.assert_array_equal(steps[0][0][0], steps[1][0][0])
    assert steps[0][0][1:] == steps[1][0][1:]
    ends = []
    for act in actions[3:]:
        out, ref_out = fast.step(act), ref.step(act)
        for a, b in zip(out[:3], ref_out[:3], strict=True):
            np.testing.assert_array_equal(a, b)
        _assert_infos_equal(out[3], ref_out[3])
        ends.append(out[2].tolist())
    # Env 1 (3 steps so far) ends at loop step 1, env 2 (2 steps) at step 2, env 0 (reset) at step 4.
    assert ends[:4] == [[False, True, False], [False, False, True], [False, False, False], [True, False, False]]


def test_env_is_wrapped_answers_as_for_a_monitor_wrapped_env() -> None:
    class MyMonitor(Monitor):
        pass

    venv = PusherVecEnv(3)
    ref = make_vec_env(ENV_ID, n_envs=3)
    for wrapper, expected in ((Monitor, True), (MyMonitor, False), (gym.Wrapper, True)):
        assert venv.env_is_wrapped(wrapper) == ref.env_is_wrapped(wrapper) == [expected] * 3
    assert venv.env_is_wrapped(Monitor, indices=[0, 2]) == [True, True]
    assert venv.env_is_wrapped(Monitor, indices=1) == [True]
    # The arenas carry no gymnasium wrappers (a DummyVecEnv of gym.make envs says True).
    assert venv.env_is_wrapped(TimeLimit) == [False] * 3
    assert ref.env_is_wrapped(TimeLimit) == [True] * 3
    with pytest.warns(UserWarning, match="already wrapped with a `Monitor` wrapper"):
        VecMonitor(venv)


class _Still:
    """A policy that never moves the pusher."""

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> tuple[np.ndarray, None]:
        return np.zeros((len(observation), 2), np.float32), None


def test_evaluate_policy_reads_monitor_episodes_without_warning() -> None:
    venv = PusherVecEnv(2, env_kwargs=NEAR_KW, max_episode_steps=6, seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        returns, lengths = evaluate_policy(_Still(), venv, n_eval_episodes=4, return_episode_rewards=True)
    distance = float(np.hypot(0.05, 0.0))
    assert lengths == [6, 6, 6, 6]
    assert returns == [round(sum([1 - distance / 0.1] * 6), 6)] * 4
    ref = make_vec_env(ENV_ID, n_envs=2, seed=0, env_kwargs={**NEAR_KW, "max_episode_steps": 6})
    assert evaluate_policy(_Still(), ref, n_eval_episodes=4, return_episode_rewards=True) == (returns, lengths)


def test_render_and_get_images() -> None:
    kwargs = {"render_mode": "rgb_array", "render_size": 32, "task_id": 3}
    venv = PusherVecEnv(4, env_kwargs=kwargs, seed=0)
    ref = make_vec_env(ENV_ID, n_envs=4, seed=0, env_kwargs=kwargs)
    assert venv.render_mode == ref.render_mode == "rgb_array"
    venv.reset()
    ref.reset()
    _assert_same_rollout(venv, ref, _random_actions(3, 4))
    images = venv.get_images()
    assert [(im.shape, im.dtype) for im in images] == [((32, 32, 3), np.uint8)] * 4
    for image, env in zip(images, venv.envs, strict=True):
        np.testing.assert_array_equal(image, env.render())
    big = venv.render()
    assert big.shape == (64, 64, 3)
    np.testing.assert_array_equal(big, tile_images(images))
    np.testing.assert_array_equal(big, ref.render())
    np.testing.assert_array_equal(venv.render(mode="rgb_array"), big)
    with pytest.warns(UserWarning, match="render modes are determined during the initialization"):
        assert venv.render(mode="something_else") is None

    plain = PusherVecEnv(2)
    plain.reset()
    with pytest.warns(UserWarning, match="The render mode is None, but this method assumes it is `rgb_array`"):
        assert plain.get_images() == [None, None]
    with pytest.warns(UserWarning, match="no `render_mode` was passed"):
        assert plain.render() is None


def test_close_closes_every_arena(monkeypatch: pytest.MonkeyPatch) -> None:
    venv = PusherVecEnv(3)
    closed: list[int] = []
    for i, env in enumerate(venv.envs):
        monkeypatch.setattr(env, "close", lambda i=i: closed.append(i))
    assert venv.close() is None
    assert closed == [0, 1, 2]


# ------------------------------------------------------------------ under SB3 wrappers and algorithms


def test_vec_normalize_and_vec_check_nan_give_what_they_give_on_make_vec_env() -> None:
    kwargs = {**NEAR_KW, "randomize_distractors": True, "reset_noise": 0.05}
    fast = VecNormalize(
        VecCheckNan(PusherVecEnv(2, env_kwargs=kwargs, max_episode_steps=30, seed=1), raise_exception=True)
    )
    ref = VecNormalize(make_vec_env(ENV_ID, n_envs=2, seed=1, env_kwargs={**kwargs, "max_episode_steps": 30}))
    np.testing.assert_array_equal(fast.reset(), ref.reset())
    episodes, _ = _assert_same_rollout(fast, ref, _random_actions(70, 2), raw=False)
    assert episodes == 4
    np.testing.assert_array_equal(fast.obs_rms.mean, ref.obs_rms.mean)
    np.testing.assert_array_equal(fast.ret_rms.var, ref.ret_rms.var)
    np.testing.assert_array_equal(fast.get_original_obs(), ref.get_original_obs())
    np.testing.assert_array_equal(fast.get_original_reward(), ref.get_original_reward())
    assert fast.ret_rms.var > 0


@pytest.mark.parametrize("algo", [PPO, TRPO])
def test_learning_with_the_bonus_wrapper_matches_make_vec_env(algo: type[PPO] | type[TRPO]) -> None:
    kwargs = {**NEAR_KW, "reset_noise": 0.05}

    def train(venv: VecEnv) -> PPO | TRPO:
        torch.manual_seed(0)
        np.random.seed(0)  # noqa: NPY002  (same global state for both runs)
        bonus = VecLatentEntropyBonus(venv, encoder=slice(0, 2))
        model = algo("MlpPolicy", VecNormalize(bonus), n_steps=32, batch_size=64, seed=0, device="cpu")
        model.learn(256, callback=VAERetrainCallback())
        return model

    fast = train(PusherVecEnv(2, env_kwargs=kwargs, max_episode_steps=50))
    ref = train(make_vec_env(ENV_ID, n_envs=2, env_kwargs={**kwargs, "max_episode_steps": 50}))
    assert fast.num_timesteps == ref.num_timesteps == 256
    # 128 steps per env: two 50-step episodes each.
    assert [(e["r"], e["l"]) for e in fast.ep_info_buffer] == [(e["r"], e["l"]) for e in ref.ep_info_buffer]
    assert [e["l"] for e in fast.ep_info_buffer] == [50] * 4
    fast_params, ref_params = fast.policy.state_dict(), ref.policy.state_dict()
    assert list(fast_params) == list(ref_params)
    for name in fast_params:
        assert torch.equal(fast_params[name], ref_params[name]), name


def test_rollout_logger_logs_every_step_as_on_make_vec_env() -> None:
    kwargs = {**NEAR_KW, "reset_noise": 0.05}

    def run(venv: VecEnv, path: str) -> Any:
        model = PPO("MlpPolicy", venv, n_steps=32, seed=0, device="cpu")
        model.learn(128, callback=RolloutLogger(path, task_id=0))
        return load_task_log(path)

    log = run(PusherVecEnv(2, env_kwargs=kwargs, max_episode_steps=20), "fast")
    ref = run(make_vec_env(ENV_ID, n_envs=2, env_kwargs={**kwargs, "max_episode_steps": 20}), "ref")
    manifest = read_manifest("fast")
    # Two rollouts of 32 steps x 2 envs; each env ends episodes at its steps 20, 40 and 60.
    assert (manifest["n_steps"], manifest["n_episodes"], manifest["complete"]) == (128, 6, True)
    assert log.n_steps == 128
    assert (int(log.truncated.sum()), int(log.terminated.sum())) == (6, 0)
    for name in ("obs", "reward", "episode", "terminated", "truncated"):
        np.testing.assert_array_equal(getattr(log, name), getattr(ref, name))
    assert log.reward.max() > 0


# ------------------------------------------------------------------ factory


def test_make_pusher_vec_env_mirrors_make_vec_env() -> None:
    import inspect

    ours = inspect.signature(make_pusher_vec_env).parameters
    theirs = inspect.signature(make_vec_env).parameters
    assert list(ours) == ["n_envs", "seed", "env_kwargs", "max_episode_steps"]
    assert [ours[p].default for p in ("n_envs", "seed", "env_kwargs")] == [
        theirs[p].default for p in ("n_envs", "seed", "env_kwargs")
    ]
    default = make_pusher_vec_env()
    assert (default.num_envs, default.max_episode_steps, default.render_mode) == (1, 100, "rgb_array")
    venv = make_pusher_vec_env(3, seed=2, env_kwargs={"task_id": 9, "render_size": 32})
    assert venv.env_kwargs == {"render_mode": "rgb_array", "task_id": 9, "render_size": 32}
    assert venv.get_attr("render_mode") == ["rgb_array"] * 3  # make_vec_env's default for an env id
    assert make_pusher_vec_env(env_kwargs={"render_mode": None}).render_mode is None
    assert make_pusher_vec_env(2, max_episode_steps=9).max_episode_steps == 9
    ref = make_vec_env(ENV_ID, n_envs=3, seed=2, env_kwargs={"task_id": 9, "render_size": 32})
    np.testing.assert_array_equal(venv.reset(), ref.reset())
    _assert_same_rollout(venv, ref, _random_actions(20, 3))
    np.testing.assert_array_equal(venv.render(), ref.render())
