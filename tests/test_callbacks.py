from __future__ import annotations

import csv
import os
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from sb3_contrib import TRPO
from stable_baselines3 import A2C, PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.logger import configure
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor
from toy_envs import BoxActionsEnv, CounterEnv

from sb3_latent_bonus import (
    ActionEntropyBonusCallback,
    BonusCheckpointCallback,
    BonusModel,
    LatentEntropyBonusWrapper,
    VAERetrainCallback,
    VecLatentEntropyBonus,
    find_bonus_models,
)
from sb3_latent_bonus.callbacks import save_bonus_beside

# CounterEnv(length=5): every episode's task return is exactly 1 (reward 1 at t == 3).
TASK_RETURN = 1.0


def _ppo(env: object, **kwargs: object) -> PPO:
    return PPO("MlpPolicy", env, n_steps=20, batch_size=20, n_epochs=1, seed=0, device="cpu", **kwargs)  # type: ignore[arg-type]


def _returns(algo: object) -> list[float]:
    return [ep["r"] for ep in algo.ep_info_buffer]  # type: ignore[attr-defined]


def test_monitor_inside_the_gym_wrapper_reports_the_task_return() -> None:
    env = LatentEntropyBonusWrapper(CounterEnv(), beta=10.0)
    algo = _ppo(env).learn(60, callback=VAERetrainCallback())
    assert _returns(algo) and set(_returns(algo)) == {TASK_RETURN}
    env.training = False
    mean, _ = evaluate_policy(algo, env, n_eval_episodes=3)
    assert mean == TASK_RETURN


def test_monitor_outside_the_gym_wrapper_reports_the_task_return_with_the_callback() -> None:
    env = Monitor(LatentEntropyBonusWrapper(CounterEnv(), beta=10.0, monitor=False))
    algo = _ppo(env).learn(60, callback=VAERetrainCallback())
    assert model_bonus_given(algo)
    assert _returns(algo) and set(_returns(algo)) == {TASK_RETURN}


def model_bonus_given(algo: PPO) -> bool:
    assert algo.env is not None
    return all(m.iteration >= 2 for m in find_bonus_models(algo.env))


@pytest.mark.parametrize("order", ["vecmonitor_outside", "monitor_inside"])
def test_vec_wrapper_and_monitors_report_the_task_return(order: str) -> None:
    if order == "monitor_inside":
        venv = VecLatentEntropyBonus(make_vec_env(CounterEnv, n_envs=2), beta=10.0, scoring="step")
    else:
        venv = VecMonitor(VecLatentEntropyBonus(DummyVecEnv([CounterEnv] * 2), beta=10.0, scoring="step"))
    algo = _ppo(venv).learn(80, callback=VAERetrainCallback())
    assert model_bonus_given(algo)
    assert _returns(algo) and set(_returns(algo)) == {TASK_RETURN}


def _logged_rows(tmp_path: Path, **bonus_kwargs: Any) -> list[dict[str, str]]:
    """The rows of ``progress.csv`` after 120 PPO steps on a bonus-wrapped VecEnv with the callback."""
    venv = VecLatentEntropyBonus(make_vec_env(CounterEnv, n_envs=2), beta=0.5, **bonus_kwargs)
    algo = _ppo(venv)
    algo.set_logger(configure(str(tmp_path / "log"), ["csv"]))
    algo.learn(120, callback=VAERetrainCallback())
    with open(tmp_path / "log" / "progress.csv") as f:
        return list(csv.DictReader(f))


def test_callback_logs_the_bonus_and_vae_keys(tmp_path: Path) -> None:
    rows = _logged_rows(tmp_path)
    keys = set(rows[-1])
    for key in ("bonus/mean", "bonus/std", "bonus/beta", "vae/loss", "vae/n_latents", "bonus/extrinsic_ep_rew_mean"):
        assert key in keys, key
    assert float(rows[-1]["vae/n_latents"]) == 40
    assert float(rows[-1]["bonus/extrinsic_ep_rew_mean"]) == TASK_RETURN
    assert float(rows[0]["bonus/mean"]) == 0.0  # the first rollout had no VAE yet
    assert float(rows[-1]["bonus/std"]) > 0.0


@pytest.mark.parametrize(("density", "logs_loss"), [("rnd", True), ("re3", False)])
def test_callback_logs_a_loss_only_for_a_model_that_learns(tmp_path: Path, density: str, logs_loss: bool) -> None:
    rows = _logged_rows(tmp_path, density=density)
    assert float(rows[-1]["vae/n_latents"]) == 40
    losses = [row.get("vae/loss", "") for row in rows]
    if logs_loss:
        assert all(loss != "" and float(loss) >= 0.0 for loss in losses)
    else:  # RE3's fit returns nan: the key is never written
        assert "vae/loss" not in rows[-1]


def test_callback_without_a_bonus_wrapper_raises() -> None:
    with pytest.raises(ValueError, match="no bonus wrapper in the training env"):
        _ppo(make_vec_env(CounterEnv, n_envs=1)).learn(20, callback=VAERetrainCallback())


def test_gym_wrapper_in_subprocess_workers_is_refused_with_advice() -> None:
    venv = make_vec_env(
        CounterEnv,
        n_envs=2,
        vec_env_cls=SubprocVecEnv,
        vec_env_kwargs={"start_method": "fork"},
        wrapper_class=LatentEntropyBonusWrapper,
        wrapper_kwargs={"beta": 0.1},
    )
    try:
        with pytest.raises(ValueError, match=r"worker processes of SubprocVecEnv.*VecLatentEntropyBonus\(venv"):
            _ppo(venv).learn(20, callback=VAERetrainCallback())
    finally:
        venv.close()


@pytest.mark.parametrize("scoring", ["auto", "step", "rollout"])
def test_off_policy_algorithms_are_refused_clearly(scoring: str) -> None:
    from stable_baselines3 import SAC

    venv = VecLatentEntropyBonus(DummyVecEnv([CounterEnv]), beta=0.1, scoring=scoring)
    algo = SAC("MlpPolicy", venv, learning_starts=5, train_freq=5, seed=0, device="cpu")
    with pytest.raises(ValueError, match=r"supports on-policy algorithms \(PPO, A2C, TRPO\), got SAC"):
        algo.learn(30, callback=VAERetrainCallback())
    assert venv.bonus_model.iteration == 0


def test_save_load_resume_continues_with_the_same_bonus(tmp_path: Path) -> None:
    venv = VecLatentEntropyBonus(make_vec_env(CounterEnv, n_envs=2), beta=0.5)
    algo = _ppo(venv).learn(80, callback=VAERetrainCallback())  # 2 rollouts of 2 x 20 steps
    algo.save(tmp_path / "model.zip")
    (path,) = save_bonus_beside(tmp_path / "model.zip", venv)
    assert path.name == "model_bonus.pt"
    resumed_env = VecLatentEntropyBonus.load(path, make_vec_env(CounterEnv, n_envs=2))
    assert resumed_env.bonus_model.iteration == venv.bonus_model.iteration == 2
    obs = np.random.default_rng(0).uniform(0, 1, size=(5, 2))
    np.testing.assert_array_equal(resumed_env.bonus_model.bonus(obs)[0], venv.bonus_model.bonus(obs)[0])
    resumed = PPO.load(tmp_path / "model.zip", env=resumed_env, device="cpu")
    resumed.learn(40, callback=VAERetrainCallback(), reset_num_timesteps=False)
    assert resumed_env.bonus_model.iteration == 3


def test_checkpoint_callback_saves_model_and_bonus_together(tmp_path: Path) -> None:
    venv = VecLatentEntropyBonus(make_vec_env(CounterEnv, n_envs=1), beta=0.5)
    ckpt = BonusCheckpointCallback(save_freq=20, save_path=str(tmp_path), name_prefix="run")
    _ppo(venv).learn(40, callback=[VAERetrainCallback(), ckpt])
    files = sorted(os.listdir(tmp_path))
    assert files == ["run_20_steps.zip", "run_40_steps.zip", "run_bonus_20_steps.pt", "run_bonus_40_steps.pt"]
    assert BonusModel.load(tmp_path / "run_bonus_40_steps.pt").iteration == 1


class _RewardSpy(ActionEntropyBonusCallback):
    """Records each step's rewards before and after the bonus, the log-probabilities and the actions."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.seen: list[tuple[np.ndarray, ...]] = []

    def _on_step(self) -> bool:
        before = self.locals["rewards"].copy()
        ok = super()._on_step()
        log_probs = self.locals["log_probs"].numpy().copy()
        self.seen.append((before, self.locals["rewards"].copy(), log_probs, self.locals["actions"].copy()))
        return ok


@pytest.mark.parametrize(
    ("algo_cls", "kwargs"),
    [(PPO, {"batch_size": 16}), (A2C, {}), (TRPO, {"batch_size": 16})],
    ids=["PPO", "A2C", "TRPO"],
)
def test_action_entropy_bonus_reaches_the_buffer(algo_cls: type, kwargs: dict) -> None:
    beta = 0.1
    env = make_vec_env(lambda: CounterEnv(length=1000), n_envs=2)
    algo = algo_cls("MlpPolicy", env, n_steps=8, seed=0, device="cpu", **kwargs)
    spy = _RewardSpy(beta=beta)
    algo.learn(16, callback=spy)
    for before, after, log_probs, _ in spy.seen:
        np.testing.assert_allclose(after, before - beta * log_probs, rtol=1e-6)
    np.testing.assert_allclose(algo.rollout_buffer.rewards[-1], spy.seen[-1][1], rtol=1e-6)


@pytest.mark.parametrize(("low", "high", "shape"), [(-1.0, 1.0, (1,)), (-1.0, 3.0, (2, 2))], ids=["1", "2x2"])
def test_bounded_action_entropy_bonus_is_the_density_of_the_squashed_action(
    low: float, high: float, shape: tuple[int, ...]
) -> None:
    beta = 0.1
    env = make_vec_env(lambda: BoxActionsEnv(low, high, shape), n_envs=2)
    spy = _RewardSpy(beta=beta, bounded=True)
    PPO("MlpPolicy", env, n_steps=8, batch_size=16, seed=0, device="cpu").learn(16, callback=spy)
    assert len(spy.seen) == 8
    centre, half_width = (high + low) / 2, (high - low) / 2
    for before, after, log_probs, actions in spy.seen:
        u = (actions.astype(np.float64).reshape(2, -1) - centre) / half_width
        expected = -log_probs + np.log(1 - np.tanh(u) ** 2).sum(axis=1)
        np.testing.assert_allclose(after, before + beta * expected, rtol=1e-5)


def test_the_squash_jacobian_is_exact_and_scales_with_the_box() -> None:
    from sb3_latent_bonus.callbacks import _log_tanh_jacobian

    zero, one = np.zeros(1), np.ones(1)
    assert _log_tanh_jacobian(np.zeros((1, 3)), np.zeros(3), np.ones(3)).tolist() == [0.0]
    assert _log_tanh_jacobian(np.array([[1.0]]), one, 2 * one).tolist() == [0.0]  # the centre of [-1, 3]
    np.testing.assert_allclose(_log_tanh_jacobian(np.array([[3.0]]), one, 2 * one), np.log(1 - np.tanh(1.0) ** 2))
    np.testing.assert_allclose(_log_tanh_jacobian(np.array([[0.5]]), zero, one), np.log(1 - np.tanh(0.5) ** 2))
    far = _log_tanh_jacobian(np.array([[30.0], [-30.0]]), zero, one)  # 1 - tanh(30)^2 rounds to 0
    np.testing.assert_allclose(far, [2 * (np.log(2) - 30)] * 2, rtol=1e-12)


def test_the_bounded_bonus_has_a_mean_below_the_box_log_volume_for_every_std() -> None:
    """Its mean over samples of N(0, std) is the squashed action's entropy, at most log 2 on
    [-1, 1] for every std; the Gaussian's own -log pi grows as log std."""
    from sb3_latent_bonus.callbacks import _log_tanh_jacobian

    rng = np.random.default_rng(0)
    bounded, gaussian = [], []
    for std in (0.3, 1.0, 3.0, 100.0):
        a = rng.normal(0.0, std, size=(100_000, 1))
        neg_log_pi = 0.5 * (a[:, 0] / std) ** 2 + np.log(std) + 0.5 * np.log(2 * np.pi)
        gaussian.append(neg_log_pi.mean())
        bounded.append((neg_log_pi + _log_tanh_jacobian(a, np.zeros(1), np.ones(1))).mean())
    assert np.all(np.diff(gaussian) > 0) and max(bounded) < np.log(2)
    assert bounded[3] < bounded[0] < bounded[1]  # a std far beyond the box lowers it


def test_the_bounded_bonus_refuses_what_it_cannot_bound() -> None:
    from stable_baselines3.common.envs import IdentityEnv

    with pytest.raises(ValueError, match="bounded must be True or False"):
        ActionEntropyBonusCallback(bounded=1)  # type: ignore[arg-type]
    discrete = PPO("MlpPolicy", IdentityEnv(3), n_steps=8, batch_size=8, device="cpu")
    with pytest.raises(ValueError, match="bounded=True needs a Box action space with finite bounds"):
        discrete.learn(8, callback=ActionEntropyBonusCallback(bounded=True))
    squash = {"squash_output": True}
    squashed = PPO("MlpPolicy", CounterEnv(), n_steps=8, batch_size=8, use_sde=True, policy_kwargs=squash, device="cpu")
    with pytest.raises(ValueError, match="squash_output=True"):
        squashed.learn(8, callback=ActionEntropyBonusCallback(bounded=True))
    flat = PPO("MlpPolicy", BoxActionsEnv(0.0, 0.0, (1,)), n_steps=8, batch_size=8, device="cpu")
    with pytest.raises(ValueError, match="every action dimension to have high > low"):
        flat.learn(8, callback=ActionEntropyBonusCallback(bounded=True))


def test_self_imitation_reads_the_reward_before_the_action_entropy_bonus() -> None:
    """The action-entropy bonus is positive at every step; self-imitation must not take every
    episode for a success (the callback writes info["extrinsic_reward"] as the wrappers do)."""
    from functools import partial

    from sb3_latent_bonus import SelfImitationCallback

    never = partial(CounterEnv, rewarded_step=99)
    sil = SelfImitationCallback()
    model = PPO("MlpPolicy", DummyVecEnv([never] * 2), n_steps=10, batch_size=20, n_epochs=1, seed=0, device="cpu")
    model.learn(40, callback=[ActionEntropyBonusCallback(beta=1.0), sil])
    assert sil.n_transitions == 0
    sil = SelfImitationCallback()
    model = PPO("MlpPolicy", DummyVecEnv([CounterEnv] * 2), n_steps=10, batch_size=20, n_epochs=1, seed=0, device="cpu")
    model.learn(40, callback=[ActionEntropyBonusCallback(beta=1.0), sil])
    assert sil.n_transitions == 24  # the rewarded episodes, up to their reward, as without the bonus


def test_the_bonus_share_of_rewards_and_advantages_is_logged() -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import configure

    from sb3_latent_bonus.callbacks import _share

    assert (_share(1.0, 3.0), _share(0.0, 0.0), _share(2.0, 0.0)) == (0.25, 0.0, 1.0)
    venv = VecLatentEntropyBonus(DummyVecEnv([lambda: CounterEnv(length=5)] * 2), beta=0.5)
    algo = PPO("MlpPolicy", venv, n_steps=10, batch_size=20, n_epochs=1, seed=0, device="cpu")
    algo.set_logger(configure(None, []))
    given: list[np.ndarray] = []
    stored: list[np.ndarray] = []  # the buffer's rewards before the bonus: task reward + time-limit bootstrap
    original_bonus = venv.bonus_model.bonus

    def spy(obs: np.ndarray) -> np.ndarray:
        out = original_bonus(obs)
        given.append(out)
        stored.append(algo.rollout_buffer.rewards.copy())
        return out

    venv.bonus_model.bonus = spy  # type: ignore[method-assign]
    logged: list[tuple[float, float]] = []
    record = algo.logger.record

    def keep(key: str, value: object, exclude: object = None) -> None:
        if key == "bonus/reward_share":
            logged.append((float(value), 0.0))  # type: ignore[arg-type]
        elif key == "bonus/advantage_share":
            logged[-1] = (logged[-1][0], float(value))  # type: ignore[arg-type]
        record(key, value, exclude)  # type: ignore[arg-type]

    algo.logger.record = keep  # type: ignore[method-assign]
    algo.learn(40, callback=VAERetrainCallback())
    assert len(logged) == 2 and logged[0] == (0.0, 0.0)  # no VAE before the first refit: no bonus
    bonus, rest = np.abs(given[1]).sum(), np.abs(stored[1]).sum()
    assert rest > 4.0  # 4 task rewards (t=3 twice per env) plus SB3's bootstrap at the 4 truncations
    assert logged[1][0] == pytest.approx(bonus / (bonus + rest), rel=1e-5)
    assert 0.0 < logged[1][1] < 1.0


def _imitating(
    env_fn: object = CounterEnv,
    algo_cls: type = PPO,
    steps: int = 40,
    policy: str = "MlpPolicy",
    log_dir: Path | None = None,
    **kwargs: object,
) -> tuple:
    """An algorithm on 2 envs (rollouts of 2 x 10 steps) trained ``steps`` env steps with a
    SelfImitationCallback(**kwargs); returns both."""
    from sb3_latent_bonus import SelfImitationCallback

    callback = SelfImitationCallback(**kwargs)  # type: ignore[arg-type]
    extra = {"batch_size": 20, "n_epochs": 1} if algo_cls is PPO else {}
    model = algo_cls(policy, DummyVecEnv([env_fn] * 2), n_steps=10, seed=0, device="cpu", **extra)  # type: ignore[list-item]
    model.set_logger(configure(None if log_dir is None else str(log_dir), [] if log_dir is None else ["csv"]))
    model.learn(steps, callback=callback, log_interval=1)
    return model, callback


def test_self_imitation_keeps_successful_episodes_up_to_their_last_reward() -> None:
    """CounterEnv(length=5): reward 1 at the 3rd step, so each episode keeps the observations
    t = 0, 1, 2 before its first three steps and the actions taken there."""
    model, callback = _imitating()
    assert callback.kept_episodes == 8  # 40 steps of 2 envs / 5
    assert callback.n_transitions == 24
    np.testing.assert_allclose([float(o[0]) for o in callback.observations], [0.0, 0.1, 0.2] * 8, rtol=0, atol=1e-7)
    # the last rollout's actions (the buffer is flattened env by env after train()): env 0's
    # episodes at rollout steps 0-2 and 5-7, env 1's likewise, kept in the order they ended
    flat = model.rollout_buffer.actions
    expected = [flat[env * 10 + step] for start in (0, 5) for env in (0, 1) for step in range(start, start + 3)]
    np.testing.assert_array_equal(np.stack(callback.actions[-12:]), np.stack(expected))


def test_self_imitation_ignores_unrewarded_episodes_and_the_bonus() -> None:
    from functools import partial

    _, callback = _imitating(partial(CounterEnv, rewarded_step=99))
    assert callback.n_transitions == 0 and callback.kept_episodes == 0
    assert callback.update() is None  # nothing to imitate: no step
    # the bonus wrapper's rewards are positive at every step; only the extrinsic one counts
    from sb3_latent_bonus import SelfImitationCallback

    venv = VecLatentEntropyBonus(DummyVecEnv([partial(CounterEnv, rewarded_step=99)] * 2), beta=10.0, scoring="step")
    sil = SelfImitationCallback()
    PPO("MlpPolicy", venv, n_steps=10, batch_size=20, n_epochs=1, seed=0, device="cpu").learn(20, callback=sil)
    assert sil.n_transitions == 0
    # a threshold above the task return keeps nothing either
    assert _imitating(reward_threshold=1.0)[1].n_transitions == 0


def test_self_imitation_trains_the_actor_only_and_raises_the_likelihood() -> None:
    import torch

    model, callback = _imitating(n_updates=0, learning_rate=1e-2)
    policy = model.policy
    obs = torch.as_tensor(np.stack(callback.observations))
    actions = torch.as_tensor(np.stack(callback.actions))
    before = {k: v.clone() for k, v in policy.state_dict().items()}
    with torch.no_grad():
        old = policy.get_distribution(obs).log_prob(actions).mean()
    callback.n_updates = 20
    loss = callback.update()
    assert loss is not None and model.logger.name_to_value["sil/loss"] == loss
    with torch.no_grad():
        new = policy.get_distribution(obs).log_prob(actions).mean()
    assert new > old
    after = policy.state_dict()
    changed = {k for k in before if not torch.equal(before[k], after[k])}
    assert changed and all(k.startswith(("mlp_extractor.policy_net", "action_net")) for k in changed)
    assert all(p.grad is None for p in policy.parameters())  # the algorithm's next step starts clean

    # with train_log_std=True the noise is fitted too
    model, callback = _imitating(n_updates=0, learning_rate=1e-2, train_log_std=True)
    log_std = model.policy.log_std.detach().clone()
    callback.n_updates = 20
    callback.update()
    assert not torch.equal(model.policy.log_std.detach(), log_std)
    assert all(torch.equal(a, b) for k, (a, b) in _pairs(before, model.policy.state_dict()) if "value" in k)


@pytest.mark.parametrize("n_updates", [5, 1])
def test_self_imitation_steps_are_those_of_stacking_each_minibatch(n_updates: int) -> None:
    """update() stacks the stored transitions once and takes each minibatch from them (5 steps
    of 8 on 36 transitions) or stacks each minibatch's rows (1 step): either way the same draws,
    losses and weights as the plain per-minibatch loop, bit for bit."""
    import torch

    model, callback = _imitating(n_updates=0, batch_size=8, seed=3, steps=60)
    reference_model, reference = _imitating(n_updates=0, batch_size=8, seed=3, steps=60)
    assert callback.n_transitions == 36 and (2 * n_updates * 8 >= 36) == (n_updates == 5)
    callback.n_updates = n_updates
    losses = [callback.update() for _ in range(2)]

    policy = reference_model.policy
    optimizer = reference._optimizer
    expected = []
    for _ in range(2):
        steps = []
        policy.set_training_mode(True)
        for _ in range(n_updates):
            n = len(reference.actions)
            rows = reference._rng.choice(n, size=min(8, n), replace=False)
            obs = torch.as_tensor(np.stack([reference.observations[j] for j in rows]))
            actions = torch.as_tensor(np.stack([reference.actions[j] for j in rows]))
            loss = torch.clamp(-policy.get_distribution(obs).log_prob(actions), max=reference.max_nlogp).mean()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            policy.zero_grad(set_to_none=True)
            steps.append(float(loss.detach()))
        policy.set_training_mode(False)
        expected.append(float(np.mean(steps)))
    assert losses == expected
    assert all(torch.equal(a, b) for _, (a, b) in _pairs(model.policy.state_dict(), policy.state_dict()))


def test_self_imitation_takes_optimizer_kwargs() -> None:
    """``{"fused": True}`` makes the callback's Adam torch's fused one: the same steps to
    float rounding as the default per-tensor loop."""
    import torch

    fused_model, fused = _imitating(n_updates=0, seed=2, optimizer_kwargs={"fused": True})
    plain_model, plain = _imitating(n_updates=0, seed=2)
    assert fused._optimizer is not None and fused._optimizer.param_groups[0]["fused"]
    assert plain._optimizer is not None and not plain._optimizer.param_groups[0]["fused"]
    fused.n_updates = plain.n_updates = 10
    assert fused.update() == pytest.approx(plain.update(), rel=1e-6)
    for _, (a, b) in _pairs(fused_model.policy.state_dict(), plain_model.policy.state_dict()):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-7)


def _pairs(a: dict, b: dict) -> list:
    return [(k, (a[k], b[k])) for k in a]


def test_train_log_std_needs_a_gaussian_policy() -> None:
    from sb3_latent_bonus import SelfImitationCallback

    model = PPO("MlpPolicy", make_vec_env("CartPole-v1", n_envs=1, seed=0), n_steps=16, batch_size=16, device="cpu")
    with pytest.raises(ValueError, match="train_log_std=True needs a policy with a log_std parameter"):
        model.learn(16, callback=SelfImitationCallback(train_log_std=True))


@pytest.mark.parametrize("algo_cls", [A2C, TRPO])
def test_self_imitation_runs_with_other_on_policy_algorithms_and_dict_observations(
    algo_cls: type, tmp_path: Path
) -> None:
    from toy_envs import DictCounterEnv

    for env_fn, policy in ((CounterEnv, "MlpPolicy"), (DictCounterEnv, "MultiInputPolicy")):
        log_dir = tmp_path / policy
        _, callback = _imitating(env_fn, algo_cls, 60, policy, log_dir, n_updates=2)
        assert callback.n_transitions == 36
        with open(log_dir / "progress.csv") as f:
            rows = list(csv.DictReader(f))
        losses = [float(r["sil/loss"]) for r in rows if r.get("sil/loss")]
        assert losses and all(np.isfinite(losses))  # the steps ran after the first and second updates
    assert set(callback.observations[0]) == {"t"}


def test_self_imitation_drops_the_oldest_transitions() -> None:
    _, callback = _imitating(buffer_size=10)
    assert callback.n_transitions == 10 and callback.kept_episodes == 8
    assert callback.episode_lengths == [1, 3, 3, 3]  # the oldest episode cut to its last transition
    np.testing.assert_allclose([float(o[0]) for o in callback.observations], [0.2] + [0.0, 0.1, 0.2] * 3, atol=1e-7)


def _episode(tag: float, rewards: list[float]) -> list[tuple[object, np.ndarray, float]]:
    """A made-up episode: observation ``[tag, t]`` and action ``[t]`` at step t."""
    return [(np.array([tag, t], np.float32), np.array([float(t)], np.float32), r) for t, r in enumerate(rewards)]


def test_keep_best_keeps_the_episodes_of_the_highest_return() -> None:
    from sb3_latent_bonus import SelfImitationCallback

    sil = SelfImitationCallback(keep_best=2)
    for tag, rewards in ((1, [0, 1, 0]), (2, [0, 0, 3, 0]), (3, [2, 0]), (4, [0.5]), (5, [0, 0, 0])):
        sil._keep(_episode(tag, rewards))
    # kept in order: 1 (return 1), 2 (3), 3 (2) drops 1, 4 (0.5) drops itself, 5 is no success
    assert sil.kept_episodes == 4 and sil.episode_returns == [3.0, 2.0] and sil.episode_lengths == [3, 1]
    assert [tuple(o) for o in sil.observations] == [(2, 0), (2, 1), (2, 2), (3, 0)]  # up to the last reward
    assert [float(a[0]) for a in sil.actions] == [0, 1, 2, 0]
    sil._keep(_episode(6, [0, 2]))  # a tie with episode 3 (return 2): the older one goes
    assert sil.episode_returns == [3.0, 2.0] and [tuple(o) for o in sil.observations][-2:] == [(6, 0), (6, 1)]

    both = SelfImitationCallback(keep_best=3, buffer_size=4)
    for tag, rewards in ((1, [0, 0, 1]), (2, [0, 5]), (3, [4, 0])):
        both._keep(_episode(tag, rewards))
    # 3 + 2 transitions exceed 4 by one: the oldest episode loses its first transition; the third
    # episode's one transition costs it one more, so it keeps its last (rewarded) one
    assert both.episode_returns == [1.0, 5.0, 4.0] and both.episode_lengths == [1, 2, 1] and both.n_transitions == 4
    assert [tuple(o) for o in both.observations] == [(1, 2), (2, 0), (2, 1), (3, 0)]


def test_keep_best_in_a_learning_run_keeps_the_newest_of_equal_returns() -> None:
    """In a learning run every CounterEnv episode has return 1: keep_best=2 keeps the two newest."""
    _, callback = _imitating(keep_best=2)
    assert callback.kept_episodes == 8 and callback.episode_lengths == [3, 3] and callback.n_transitions == 6


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_updates": -1}, "n_updates must be an int >= 0"),
        ({"batch_size": 0}, "batch_size must be an int >= 1"),
        ({"buffer_size": 2.5}, "buffer_size must be an int >= 1"),
        ({"learning_rate": 0.0}, "learning_rate must be a number > 0"),
        ({"max_nlogp": -1}, "max_nlogp must be a number > 0"),
        ({"reward_threshold": "high"}, "reward_threshold must be a number"),
        ({"keep_best": 0}, "keep_best must be an int >= 1"),
        ({"optimizer_kwargs": [("fused", True)]}, "optimizer_kwargs must be a dict"),
        ({"optimizer_kwargs": {"lr": 0.1}}, "the learning rate is learning_rate"),
        ({"optimizer_kwargs": {"momentum": 0.9}}, "optimizer_kwargs do not fit torch.optim.Adam"),
        ({"optimizer_kwargs": {"betas": (0.9, 1.5)}}, "optimizer_kwargs do not fit torch.optim.Adam"),
    ],
)
def test_self_imitation_refuses_bad_arguments(kwargs: dict[str, object], match: str) -> None:
    from sb3_latent_bonus import SelfImitationCallback

    with pytest.raises(ValueError, match=match):
        SelfImitationCallback(**kwargs)  # type: ignore[arg-type]


def test_self_imitation_needs_an_on_policy_algorithm() -> None:
    from stable_baselines3 import SAC

    from sb3_latent_bonus import SelfImitationCallback

    with pytest.raises(RuntimeError, match="before the callback was initialised"):
        SelfImitationCallback().update()
    model = SAC("MlpPolicy", DummyVecEnv([CounterEnv]), learning_starts=1, seed=0, device="cpu")
    with pytest.raises(ValueError, match="needs an on-policy algorithm"):
        model.learn(5, callback=SelfImitationCallback())


def test_self_imitation_changes_nothing_before_a_success() -> None:
    from functools import partial

    import torch

    never = partial(CounterEnv, rewarded_step=99)
    with_it, _ = _imitating(never, steps=60)
    model = PPO("MlpPolicy", DummyVecEnv([never] * 2), n_steps=10, batch_size=20, n_epochs=1, seed=0, device="cpu")
    model.learn(60)
    for (name, a), b in zip(with_it.policy.state_dict().items(), model.policy.state_dict().values()):
        assert torch.equal(a, b), name


def test_the_refit_runs_on_one_blas_thread(monkeypatch: pytest.MonkeyPatch) -> None:
    from tests_support import blas_threads

    seen: list[list[int]] = []
    fit = BonusModel.fit

    def spy(self: BonusModel) -> object:
        seen.append(blas_threads())
        return fit(self)

    monkeypatch.setattr(BonusModel, "fit", spy)
    env = LatentEntropyBonusWrapper(CounterEnv(), beta=10.0)
    _ppo(env).learn(60, callback=VAERetrainCallback())
    assert len(seen) == 3 and all(threads and set(threads) == {1} for threads in seen)


class _RolloutSizes(BaseCallback):
    """Records the rollout buffer's length and the algorithm's ``n_steps`` after every rollout."""

    def __init__(self) -> None:
        super().__init__()
        self.sizes: list[tuple[int, int, int]] = []

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        buffer = self.model.rollout_buffer  # type: ignore[attr-defined]
        assert buffer.full and buffer.pos == buffer.buffer_size  # SB3's train() reads a full buffer
        self.sizes.append((buffer.buffer_size, self.model.n_steps, self.model.num_timesteps))  # type: ignore[attr-defined]


def _scheduled(algo_cls: type = PPO, env: object = None, steps: int = 44, **kwargs: object) -> tuple:
    """``algo_cls`` on 2 CounterEnvs (length 5, reward at the 3rd step) with rollouts of 10
    steps per env and a RolloutLengthOnSuccess(**kwargs) after a size recorder."""
    from sb3_latent_bonus import RolloutLengthOnSuccess

    schedule = RolloutLengthOnSuccess(**kwargs)  # type: ignore[arg-type]
    sizes = _RolloutSizes()
    extra = {"batch_size": 4, "n_epochs": 1} if algo_cls is PPO else {"batch_size": 4} if algo_cls is TRPO else {}
    venv = DummyVecEnv([CounterEnv] * 2) if env is None else env
    model = algo_cls("MlpPolicy", venv, n_steps=10, seed=0, device="cpu", **extra)
    model.set_logger(configure(None, []))
    model.learn(steps, callback=[sizes, schedule])
    return model, schedule, sizes.sizes


@pytest.mark.parametrize("algo_cls", [PPO, A2C, TRPO])
def test_rollout_length_changes_after_the_rollout_of_the_first_success(algo_cls: type) -> None:
    """The first episodes end (successfully) inside the first rollout of 2 x 10 steps: it is
    trained on at 10 steps, and every later rollout has 4."""
    model, schedule, sizes = _scheduled(algo_cls, n_steps=4)
    assert sizes == [(10, 10, 20), (4, 4, 28), (4, 4, 36), (4, 4, 44)]
    assert schedule.switched_at == 20
    assert schedule.successes == 44 // 5  # every finished episode of CounterEnv is rewarded
    assert model.rollout_buffer.buffer_size == 4 and model.n_steps == 4


def test_rollout_length_waits_for_n_successes() -> None:
    # 4 episodes end in the first rollout (2 envs x 2 episodes of 5 steps), 8 by the second
    _, schedule, sizes = _scheduled(n_steps=5, n_successes=5, steps=60)
    assert [s[0] for s in sizes] == [10, 10, 5, 5]
    assert schedule.switched_at == 40


def test_rollout_length_changes_nothing_without_a_success() -> None:
    import torch

    from sb3_latent_bonus import RolloutLengthOnSuccess

    never = partial(CounterEnv, rewarded_step=99)
    model, schedule, sizes = _scheduled(env=DummyVecEnv([never] * 2), n_steps=4, steps=60)
    assert schedule.switched_at is None and schedule.successes == 0
    assert {s[0] for s in sizes} == {10}
    plain = PPO("MlpPolicy", DummyVecEnv([never] * 2), n_steps=10, batch_size=4, n_epochs=1, seed=0, device="cpu")
    plain.learn(60)
    for (name, a), b in zip(model.policy.state_dict().items(), plain.policy.state_dict().values()):
        assert torch.equal(a, b), name
    assert RolloutLengthOnSuccess(n_steps=4).switched_at is None


def test_rollout_length_counts_the_task_reward_not_the_bonus() -> None:
    """With a latent bonus relabelling each rollout (scoring after the rollout) and the
    action-entropy bonus on every step, an unrewarded task never switches; a rewarded one does,
    and the bonus's relabelling reads the resized buffer."""
    from sb3_latent_bonus import RolloutLengthOnSuccess

    never = partial(CounterEnv, rewarded_step=99)
    for env_fn, expected in ((never, {10}), (CounterEnv, {10, 4})):
        venv = VecLatentEntropyBonus(DummyVecEnv([env_fn] * 2), beta=10.0, scoring="rollout")
        schedule = RolloutLengthOnSuccess(n_steps=4)
        sizes = _RolloutSizes()
        model = PPO("MlpPolicy", venv, n_steps=10, batch_size=4, n_epochs=1, seed=0, device="cpu")
        model.set_logger(configure(None, []))
        model.learn(44, callback=[VAERetrainCallback(), ActionEntropyBonusCallback(beta=1.0), sizes, schedule])
        assert {s[0] for s in sizes.sizes} == expected


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_steps": 0}, "n_steps must be an int >= 1"),
        ({"n_steps": 4.0}, "n_steps must be an int >= 1"),
        ({"n_steps": 4, "n_successes": 0}, "n_successes must be an int >= 1"),
        ({"n_steps": 4, "reward_threshold": "0"}, "reward_threshold must be a number"),
    ],
)
def test_rollout_length_refuses_bad_arguments(kwargs: dict[str, object], match: str) -> None:
    from sb3_latent_bonus import RolloutLengthOnSuccess

    with pytest.raises(ValueError, match=match):
        RolloutLengthOnSuccess(**kwargs)  # type: ignore[arg-type]


def test_rollout_length_needs_an_on_policy_algorithm() -> None:
    from stable_baselines3 import SAC

    from sb3_latent_bonus import RolloutLengthOnSuccess

    model = SAC("MlpPolicy", DummyVecEnv([CounterEnv]), learning_starts=1, seed=0, device="cpu")
    with pytest.raises(ValueError, match="needs an on-policy algorithm"):
        model.learn(5, callback=RolloutLengthOnSuccess(n_steps=4))
    ppo = PPO("MlpPolicy", DummyVecEnv([CounterEnv]), n_steps=10, batch_size=10, n_epochs=1, device="cpu")
    with pytest.raises(ValueError, match=r"rollouts of one step.*raise n_steps"):
        ppo.learn(10, callback=RolloutLengthOnSuccess(n_steps=1))


class _RolloutStd(BaseCallback):
    """After every rollout: the policy's action std, and the largest gap between the buffer's
    log-probabilities and the policy's own for the buffer's actions (0: the rollout was drawn
    with the std the policy has now)."""

    def __init__(self) -> None:
        super().__init__()
        self.stds: list[float] = []
        self.gaps: list[float] = []

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        import torch

        buffer, policy = self.model.rollout_buffer, self.model.policy  # type: ignore[attr-defined]
        obs = torch.as_tensor(buffer.observations.reshape(-1, *buffer.obs_shape))
        actions = torch.as_tensor(buffer.actions.reshape(-1, buffer.action_dim))
        with torch.no_grad():
            log_probs = policy.get_distribution(obs).log_prob(actions).numpy()
        self.gaps.append(float(np.abs(log_probs - buffer.log_probs.reshape(-1)).max()))
        self.stds.append(float(policy.log_std.exp().mean()))


@pytest.mark.parametrize("algo", ["ppo", "fast_trpo"])
def test_max_action_std_caps_the_std_each_rollout_is_drawn_with(algo: str) -> None:
    """log_std_init=1 (std 2.7) capped at 0.3 from the start: every rollout, the NumPy
    rollouts of FastTRPO included, is drawn with a std of at most 0.3."""
    from sb3_latent_bonus import MaxActionStd
    from sb3_latent_bonus.experiments.algorithms import FastTRPO, LeanMlpPolicy

    venv = DummyVecEnv([CounterEnv] * 2)
    kwargs = {"n_steps": 10, "seed": 0, "device": "cpu", "policy_kwargs": {"log_std_init": 1.0}}
    if algo == "ppo":
        model = PPO("MlpPolicy", venv, batch_size=4, n_epochs=1, **kwargs)  # type: ignore[arg-type]
    else:
        model = FastTRPO(LeanMlpPolicy, venv, batch_size=4, **kwargs)
    cap, seen = MaxActionStd(max_std=0.3), _RolloutStd()
    model.set_logger(configure(None, []))
    model.learn(60, callback=[cap, seen])
    assert seen.stds[0] == pytest.approx(0.3) and max(seen.stds) <= 0.3 * (1 + 1e-6)  # an update may lower it
    assert max(seen.gaps) < 1e-4
    assert cap.on_from == 0


def test_max_action_std_after_a_success_waits_for_it() -> None:
    import torch

    from sb3_latent_bonus import MaxActionStd

    def learn(env_fn: object, cap: MaxActionStd | None) -> tuple[PPO, _RolloutStd]:
        venv = DummyVecEnv([env_fn] * 2)  # type: ignore[list-item]
        model = PPO(
            "MlpPolicy",
            venv,
            n_steps=10,
            batch_size=4,
            n_epochs=1,
            seed=0,
            device="cpu",
            policy_kwargs={"log_std_init": 1.0},
        )
        seen = _RolloutStd()
        model.learn(60, callback=[seen] if cap is None else [cap, seen])
        return model, seen

    # episodes succeed in the first rollout: the cap applies from the second on
    cap = MaxActionStd(max_std=0.3, n_successes=1)
    _, seen = learn(CounterEnv, cap)
    assert cap.on_from == 20 and seen.stds[0] > 2.0 and max(seen.stds[1:]) <= 0.3 * (1 + 1e-6)
    # without a success it changes nothing
    never = partial(CounterEnv, rewarded_step=99)
    cap = MaxActionStd(max_std=0.3, n_successes=1)
    capped, _ = learn(never, cap)
    plain, _ = learn(never, None)
    assert cap.on_from is None and cap.successes == 0
    for (name, a), b in zip(capped.policy.state_dict().items(), plain.policy.state_dict().values()):
        assert torch.equal(a, b), name


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"max_std": 0}, "max_std must be a number > 0"),
        ({"max_std": "1"}, "max_std must be a number > 0"),
        ({"max_std": 1.0, "n_successes": -1}, "n_successes must be an int >= 0"),
        ({"max_std": 1.0, "reward_threshold": None}, "reward_threshold must be a number"),
    ],
)
def test_max_action_std_refuses_bad_arguments(kwargs: dict[str, object], match: str) -> None:
    from sb3_latent_bonus import MaxActionStd

    with pytest.raises(ValueError, match=match):
        MaxActionStd(**kwargs)  # type: ignore[arg-type]


def test_max_action_std_needs_a_state_independent_gaussian_policy() -> None:
    import gymnasium as gym

    from sb3_latent_bonus import MaxActionStd

    discrete = PPO("MlpPolicy", gym.make("CartPole-v1"), n_steps=16, batch_size=16, device="cpu")
    with pytest.raises(ValueError, match="needs a Gaussian policy with a state-independent log_std"):
        discrete.learn(16, callback=MaxActionStd(max_std=1.0))
    sde = PPO("MlpPolicy", DummyVecEnv([CounterEnv]), n_steps=16, batch_size=16, use_sde=True, device="cpu")
    with pytest.raises(ValueError, match="use_sde=False"):
        sde.learn(16, callback=MaxActionStd(max_std=1.0))


class _RolloutSettings(BaseCallback):
    """After every rollout, before its update: the learning rate, clip range, target KL and GAE
    lambda the update will use."""

    def __init__(self) -> None:
        super().__init__()
        self.seen: list[tuple[float, float | None, float | None, float]] = []

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        model = self.model
        clip = getattr(model, "clip_range", None)
        self.seen.append(
            (
                model.lr_schedule(1.0),
                None if clip is None else clip(1.0),
                getattr(model, "target_kl", None),
                model.rollout_buffer.gae_lambda,  # type: ignore[attr-defined]
            )
        )


def _settings_run(algo_cls: type, env_fn: object = CounterEnv, steps: int = 60, **kwargs: object) -> tuple:
    """``algo_cls`` on 2 CounterEnvs (length 5, every episode rewarded) with rollouts of 10
    steps per env, a settings recorder and a SettingsOnSuccess(**kwargs) (none if empty)."""
    from sb3_latent_bonus import SettingsOnSuccess

    extra = {"batch_size": 4, "n_epochs": 1} if algo_cls is PPO else {"batch_size": 4} if algo_cls is TRPO else {}
    model = algo_cls("MlpPolicy", DummyVecEnv([env_fn] * 2), n_steps=10, seed=0, device="cpu", **extra)
    model.set_logger(configure(None, []))
    seen = _RolloutSettings()
    change = SettingsOnSuccess(**kwargs) if kwargs else None  # type: ignore[arg-type]
    model.learn(steps, callback=[seen] if change is None else [seen, change])
    return model, change, seen.seen


@pytest.mark.parametrize(
    ("algo_cls", "settings", "before", "after"),
    [
        (
            PPO,
            {"learning_rate": 1e-3, "clip_range": 0.4, "gae_lambda": 0.9},
            (3e-4, 0.2, None, 0.95),
            (1e-3, 0.4, None, 0.9),
        ),
        (PPO, {"target_kl": 0.01}, (3e-4, 0.2, None, 0.95), (3e-4, 0.2, 0.01, 0.95)),
        (TRPO, {"target_kl": 0.05, "learning_rate": 3e-3}, (1e-3, None, 0.01, 0.95), (3e-3, None, 0.05, 0.95)),
    ],
)
def test_settings_change_from_the_rollout_after_the_first_success(
    algo_cls: type, settings: dict, before: tuple, after: tuple
) -> None:
    """The first episodes end in the first rollout of 2 x 10 steps: its update has the old
    settings, every later one the new; the optimizer's learning rate follows."""
    model, change, seen = _settings_run(algo_cls, settings=settings)
    assert seen == [before, after, after]
    assert change.switched_at == 20
    assert model.policy.optimizer.param_groups[0]["lr"] == after[0]


def test_settings_change_nothing_without_a_success() -> None:
    import torch

    never = partial(CounterEnv, rewarded_step=99)
    model, change, seen = _settings_run(PPO, never, settings={"learning_rate": 1e-2, "clip_range": 0.5})
    plain, _, _ = _settings_run(PPO, never)
    assert change.switched_at is None and change.successes == 0
    assert {s[:2] for s in seen} == {(3e-4, 0.2)}
    for (name, a), b in zip(model.policy.state_dict().items(), plain.policy.state_dict().values()):
        assert torch.equal(a, b), name


def test_settings_wait_for_n_successes() -> None:
    # 4 episodes end in the first rollout, 8 by the second: the change comes after the second
    _, change, seen = _settings_run(PPO, settings={"clip_range": 0.4}, n_successes=5)
    assert [s[1] for s in seen] == [0.2, 0.2, 0.4]
    assert change.switched_at == 40


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"settings": {}}, "settings must be a non-empty dict"),
        ({"settings": [("clip_range", 0.4)]}, "settings must be a non-empty dict"),
        ({"settings": {"n_steps": 128}}, r"unknown names \['n_steps'\].*rollout length is RolloutLengthOnSuccess's"),
        ({"settings": {"clip_range": -0.1}}, r"settings\['clip_range'\] must be a number >= 0"),
        ({"settings": {"target_kl": True}}, r"settings\['target_kl'\] must be a number >= 0"),
        ({"settings": {"n_epochs": 2.0}}, r"settings\['n_epochs'\] must be an int >= 1"),
        ({"settings": {"clip_range": 0.4}, "n_successes": 0}, "n_successes must be an int >= 1"),
        ({"settings": {"clip_range": 0.4}, "reward_threshold": None}, "reward_threshold must be a number"),
    ],
)
def test_settings_on_success_refuses_bad_arguments(kwargs: dict[str, object], match: str) -> None:
    from sb3_latent_bonus import SettingsOnSuccess

    with pytest.raises(ValueError, match=match):
        SettingsOnSuccess(**kwargs)  # type: ignore[arg-type]


def test_settings_change_how_often_gsde_draws_its_noise() -> None:
    from sb3_latent_bonus import SettingsOnSuccess

    class Freq(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.seen: list[int] = []

        def _on_step(self) -> bool:
            return True

        def _on_rollout_start(self) -> None:
            self.seen.append(self.model.sde_sample_freq)

    model = PPO(
        "MlpPolicy",
        DummyVecEnv([CounterEnv] * 2),
        n_steps=10,
        batch_size=4,
        n_epochs=1,
        seed=0,
        device="cpu",
        use_sde=True,
    )
    model.set_logger(configure(None, []))
    seen = Freq()
    model.learn(60, callback=[SettingsOnSuccess(settings={"sde_sample_freq": 1}), seen])
    assert seen.seen == [-1, 1, 1]  # SB3's default, then every step from the rollout after the first success
    plain = PPO("MlpPolicy", DummyVecEnv([CounterEnv]), n_steps=10, batch_size=10, device="cpu")
    with pytest.raises(ValueError, match=r"settings\['sde_sample_freq'\] .* needs a model made with use_sde=True"):
        plain.learn(10, callback=SettingsOnSuccess(settings={"sde_sample_freq": 1}))
    with pytest.raises(ValueError, match=r"settings\['sde_sample_freq'\] must be an int >= -1"):
        SettingsOnSuccess(settings={"sde_sample_freq": -2})


def test_settings_on_success_refuses_settings_the_algorithm_lacks() -> None:
    from sb3_latent_bonus import SettingsOnSuccess

    model = TRPO("MlpPolicy", DummyVecEnv([CounterEnv]), n_steps=10, batch_size=10, device="cpu")
    with pytest.raises(ValueError, match=r"settings \['clip_range'\] are not settings of TRPO"):
        model.learn(10, callback=SettingsOnSuccess(settings={"clip_range": 0.4}))


def _gsde_model(algo_cls: type, env_fn: object = CounterEnv, **kwargs: object) -> object:
    """``algo_cls`` with gSDE on 2 CounterEnvs, rollouts of 2 x 10 steps."""
    extra = {"batch_size": 4, "n_epochs": 1} if algo_cls is PPO else {"batch_size": 4}
    model = algo_cls(
        "MlpPolicy", DummyVecEnv([env_fn] * 2), n_steps=10, seed=0, device="cpu", use_sde=True, **extra, **kwargs
    )
    model.set_logger(configure(None, []))
    return model


@pytest.mark.parametrize("algo_cls", [PPO, TRPO])
def test_sde_to_gaussian_keeps_the_mean_and_takes_gsdes_root_mean_square_std(algo_cls: type) -> None:
    import torch
    from stable_baselines3.common.distributions import DiagGaussianDistribution

    from sb3_latent_bonus import sde_to_gaussian

    model = _gsde_model(algo_cls)
    policy = model.policy
    with torch.no_grad():
        policy.log_std.add_(0.5 * torch.randn(policy.log_std.shape, generator=torch.Generator().manual_seed(1)))
    obs = np.random.default_rng(0).normal(size=(7, 2)).astype(np.float32)
    with torch.no_grad():
        before = policy.get_distribution(torch.as_tensor(obs)).distribution
        mean, var = before.mean.clone(), before.variance.clone()
    old = policy.log_std
    std = sde_to_gaussian(model, obs)
    np.testing.assert_allclose(std, var.mean(dim=0).sqrt().numpy(), rtol=1e-6)
    assert isinstance(policy.action_dist, DiagGaussianDistribution)
    assert not policy.use_sde and not model.use_sde and policy.log_std is not old
    assert policy.log_std.shape == (1,) and policy.log_std.requires_grad
    with torch.no_grad():
        after = policy.get_distribution(torch.as_tensor(obs)).distribution
    torch.testing.assert_close(after.mean, mean)
    np.testing.assert_allclose(after.stddev.numpy(), np.broadcast_to(std, (7, 1)), rtol=1e-6)
    held = [p for group in policy.optimizer.param_groups for p in group["params"]]
    assert any(p is policy.log_std for p in held) and not any(p is old for p in held)
    with pytest.raises(ValueError, match=r"needs a gSDE policy without squash_output \(use_sde=True\)"):
        sde_to_gaussian(model, obs)


class _Distributions(BaseCallback):
    """The policy's distribution class and ``exp(log_std)`` at each rollout's start (after
    the callbacks before it)."""

    def __init__(self) -> None:
        super().__init__()
        self.seen: list[tuple[str, np.ndarray]] = []

    def _on_step(self) -> bool:
        return True

    def _on_rollout_start(self) -> None:
        policy = self.model.policy
        self.seen.append((type(policy.action_dist).__name__, policy.log_std.detach().exp().numpy().copy()))


@pytest.mark.parametrize("algo_cls", [PPO, TRPO])
def test_gaussian_on_success_replaces_gsde_from_the_rollout_after_the_first_success(
    algo_cls: type, tmp_path: Path
) -> None:
    from sb3_latent_bonus import GaussianOnSuccess

    model = _gsde_model(algo_cls, sde_sample_freq=4)
    switch, seen = GaussianOnSuccess(), _Distributions()
    model.learn(60, callback=[switch, seen])
    names = [name for name, _ in seen.seen]
    assert names == ["StateDependentNoiseDistribution", "DiagGaussianDistribution", "DiagGaussianDistribution"]
    assert switch.switched_at == 20 and switch.start_std is not None
    np.testing.assert_allclose(seen.seen[1][1], switch.start_std, rtol=1e-6)  # the std it started from
    model.save(tmp_path / "model.zip")
    loaded = algo_cls.load(tmp_path / "model.zip", device="cpu")
    assert not loaded.use_sde and type(loaded.policy.action_dist).__name__ == "DiagGaussianDistribution"
    np.testing.assert_allclose(loaded.policy.log_std.detach().numpy(), model.policy.log_std.detach().numpy())


def test_gaussian_on_success_changes_nothing_without_a_success() -> None:
    import torch

    from sb3_latent_bonus import GaussianOnSuccess

    never = partial(CounterEnv, rewarded_step=99)
    switch = GaussianOnSuccess()
    model = _gsde_model(PPO, never)  # each model made just before it learns: the constructor seeds torch
    model.learn(60, callback=switch)
    plain = _gsde_model(PPO, never)
    plain.learn(60)
    assert switch.switched_at is None and model.use_sde
    for (name, a), b in zip(model.policy.state_dict().items(), plain.policy.state_dict().values()):
        assert torch.equal(a, b), name


@pytest.mark.parametrize("train_log_std", [False, True])
def test_self_imitation_follows_the_new_log_std(train_log_std: bool) -> None:
    from sb3_latent_bonus import GaussianOnSuccess, SelfImitationCallback

    model = _gsde_model(PPO)
    sil = SelfImitationCallback(n_updates=2, batch_size=4, train_log_std=train_log_std)
    model.learn(60, callback=[sil, GaussianOnSuccess()])
    held = [p for group in sil._optimizer.param_groups for p in group["params"]]  # type: ignore[union-attr]
    alive = {id(p) for p in model.policy.parameters()}
    assert all(id(p) in alive for p in held)
    assert any(p is model.policy.log_std for p in held) == train_log_std
    assert sil.update() is not None
    assert all(p.grad is None for p in model.policy.parameters())  # the new log_std's too: cleared after the steps


def test_gaussian_on_success_refuses_what_it_cannot_switch() -> None:
    from sb3_latent_bonus import GaussianOnSuccess

    plain = PPO("MlpPolicy", DummyVecEnv([CounterEnv]), n_steps=10, batch_size=10, device="cpu")
    with pytest.raises(ValueError, match="needs a model made with use_sde=True"):
        plain.learn(10, callback=GaussianOnSuccess())
    squashed = _gsde_model(PPO, policy_kwargs={"squash_output": True})
    with pytest.raises(ValueError, match="needs a policy without squash_output"):
        squashed.learn(10, callback=GaussianOnSuccess())
    from sb3_contrib import RecurrentPPO

    recurrent = RecurrentPPO("MlpLstmPolicy", DummyVecEnv([CounterEnv]), n_steps=10, batch_size=10, use_sde=True)
    with pytest.raises(ValueError, match="needs a feed-forward policy"):
        recurrent.learn(10, callback=GaussianOnSuccess())
    with pytest.raises(ValueError, match="max_observations must be an int >= 1"):
        GaussianOnSuccess(max_observations=0)
