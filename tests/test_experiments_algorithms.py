from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import pytest
import torch
from sb3_contrib import TRPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env

import sb3_latent_bonus as slb
from sb3_latent_bonus.experiments.algorithms import FastTRPO


def _venv() -> object:
    return make_vec_env(slb.ENV_ID, n_envs=4, seed=0, env_kwargs={"task_id": 2_000_000})


def _trained(cls: type, **kwargs: object) -> dict[str, torch.Tensor]:
    model = cls("MlpPolicy", _venv(), n_steps=64, batch_size=128, seed=0, device="cpu", **kwargs)
    model.learn(512)
    return {k: v.clone() for k, v in model.policy.state_dict().items()}


def test_without_subsampling_the_update_is_sb3_contribs() -> None:
    theirs = _trained(TRPO)
    ours = _trained(FastTRPO, fisher_subsample=1)
    for name, value in theirs.items():
        torch.testing.assert_close(ours[name], value, rtol=1e-4, atol=1e-5, msg=name)


def test_subsampled_fisher_products_change_the_step_but_keep_the_kl_bound() -> None:
    import copy

    from stable_baselines3.common.distributions import kl_divergence

    model = FastTRPO("MlpPolicy", _venv(), n_steps=64, batch_size=128, seed=0, device="cpu", target_kl=0.01)
    before = copy.deepcopy(model.policy)
    model.learn(256)  # one rollout of 4 x 64, one update
    obs = model.rollout_buffer.to_torch(model.rollout_buffer.observations)  # flattened by train()
    with torch.no_grad():
        old = copy.copy(before.get_distribution(obs))
        kl = float(kl_divergence(model.policy.get_distribution(obs), old).mean())
    assert 0.0 < kl < 0.01  # it moved, within the bound the line search checks on the whole batch
    full = _trained(FastTRPO, fisher_subsample=1)["action_net.weight"]
    assert not torch.allclose(_trained(FastTRPO, fisher_subsample=5)["action_net.weight"], full)


@pytest.mark.parametrize("bad", [0, -2, 1.5, True])
def test_bad_fisher_subsample_is_refused(bad: object) -> None:
    with pytest.raises(ValueError, match="fisher_subsample must be an int >= 1"):
        FastTRPO("MlpPolicy", _venv(), fisher_subsample=bad)  # type: ignore[arg-type]


def test_the_critic_takes_sb3_contribs_steps_bit_for_bit() -> None:
    """After one update (same rollout: the policies start equal) the value net and the logged
    value loss equal sb3-contrib's exactly; batch 100 leaves a smaller last minibatch."""
    from stable_baselines3.common.logger import configure

    models = []
    for cls, kwargs in ((TRPO, {}), (FastTRPO, {"fisher_subsample": 1, "manual_critic_grad": False})):
        model = cls(
            "MlpPolicy", _venv(), n_steps=64, batch_size=100, n_critic_updates=3, seed=0, device="cpu", **kwargs
        )
        model.set_logger(configure(None, []))
        model.learn(256)
        models.append(model)
    theirs, ours = (m.policy.state_dict() for m in models)
    critic = [name for name in theirs if "value" in name]
    assert critic
    for name in critic:
        assert torch.equal(ours[name], theirs[name]), name
    values = [m.logger.name_to_value["train/value_loss"] for m in models]
    assert values[0] == values[1]


def _small_trpo(steps: int = 512, **kwargs: object) -> FastTRPO:
    """FastTRPO with 3 critic epochs of minibatches of 100, trained ``steps`` steps."""
    from stable_baselines3.common.logger import configure

    model = FastTRPO(
        "MlpPolicy", _venv(), n_steps=64, batch_size=100, n_critic_updates=3, seed=0, device="cpu", **kwargs
    )
    model.set_logger(configure(None, []))
    model.learn(steps)
    return model


def _critic_after_updates(manual: bool, **policy_kwargs: object) -> tuple[dict[str, torch.Tensor], float]:
    model = _small_trpo(manual_critic_grad=manual, policy_kwargs=policy_kwargs)
    state = {k: v for k, v in model.policy.state_dict().items() if "value" in k}
    return state, model.logger.name_to_value["train/value_loss"]


@pytest.mark.parametrize("activation", [torch.nn.Tanh, torch.nn.ReLU])
def test_the_hand_written_critic_gradient_is_autograds(activation: type) -> None:
    from sb3_latent_bonus.experiments.algorithms import _MLPCritic

    manual, manual_loss = _critic_after_updates(True, activation_fn=activation)
    auto, auto_loss = _critic_after_updates(False, activation_fn=activation)
    for name in auto:
        torch.testing.assert_close(manual[name], auto[name], rtol=1e-4, atol=1e-5, msg=name)
    assert manual_loss == pytest.approx(auto_loss, rel=1e-4)
    # one minibatch: the very gradient autograd gives
    model = FastTRPO("MlpPolicy", _venv(), n_steps=64, device="cpu", policy_kwargs={"activation_fn": activation})
    critic = _MLPCritic.of(model.policy)
    assert critic is not None
    obs, returns = torch.randn(37, 18), torch.randn(37)
    loss = critic.set_mse_grad(obs, returns)
    params = [p for name, p in model.policy.named_parameters() if "value" in name]
    by_hand = [p.grad.clone() for p in params]
    model.policy.zero_grad()
    expected = torch.nn.functional.mse_loss(returns, model.policy.predict_values(obs).flatten())
    expected.backward()
    torch.testing.assert_close(loss, expected.detach())
    for p, g in zip(params, by_hand):
        torch.testing.assert_close(g, p.grad, rtol=1e-5, atol=1e-6)


def test_other_critics_fall_back_to_autograd() -> None:
    from sb3_latent_bonus.experiments.algorithms import _MLPCritic

    model = FastTRPO("MlpPolicy", _venv(), n_steps=64, device="cpu", policy_kwargs={"activation_fn": torch.nn.ELU})
    assert _MLPCritic.of(model.policy) is None
    assert _MLPCritic.of(FastTRPO("MlpPolicy", _venv(), n_steps=64, device="cpu").policy) is not None


def _learnt(algo: type, policy: object, **kwargs: object) -> dict[str, torch.Tensor]:
    model = algo(policy, _venv(), n_steps=64, seed=0, device="cpu", **kwargs)
    model.learn(512)
    return {k: v.clone() for k, v in model.policy.state_dict().items()}


@pytest.mark.parametrize(
    ("algo", "kwargs"),
    [
        ("PPO", {"batch_size": 64, "n_epochs": 2}),
        ("PPO", {"batch_size": 64, "n_epochs": 1, "policy_kwargs": {"activation_fn": torch.nn.ReLU}}),
        ("TRPO", {"batch_size": 128, "fisher_subsample": 1}),
        ("A2C", {}),
    ],
)
def test_the_lean_policy_takes_mlp_policys_steps_bit_for_bit(algo: str, kwargs: dict[str, object]) -> None:
    """Same seed, same rollouts: after 512 steps every parameter equals MlpPolicy's exactly."""
    from stable_baselines3 import A2C, PPO

    from sb3_latent_bonus.experiments.algorithms import LeanMlpPolicy

    cls = {"PPO": PPO, "TRPO": FastTRPO, "A2C": A2C}[algo]
    if cls is FastTRPO:
        kwargs = {**kwargs, "lean_rollouts": False}  # the NumPy rollouts are the policy's to float rounding
    theirs = _learnt(cls, "MlpPolicy", **kwargs)
    ours = _learnt(cls, LeanMlpPolicy, **kwargs)
    assert theirs.keys() == ours.keys()
    for name, value in theirs.items():
        assert torch.equal(ours[name], value), name


def test_the_lean_policy_matches_mlp_policy_per_call_and_falls_back_elsewhere() -> None:
    from stable_baselines3.common.policies import ActorCriticPolicy

    from sb3_latent_bonus.experiments.algorithms import LeanMlpPolicy

    venv = _venv()
    args = (venv.observation_space, venv.action_space, lambda _: 1e-3)  # type: ignore[attr-defined]
    torch.manual_seed(1)
    theirs = ActorCriticPolicy(*args)
    ours = LeanMlpPolicy(*args)
    ours.load_state_dict(theirs.state_dict())
    assert ours._lean_layers is not None
    obs = torch.randn(5, *venv.observation_space.shape)  # type: ignore[attr-defined]
    for deterministic in (True, False):
        torch.manual_seed(2)
        expected = theirs(obs, deterministic=deterministic)
        torch.manual_seed(2)
        got = ours(obs, deterministic=deterministic)
        for a, b in zip(got, expected):
            assert torch.equal(a, b)
    actions = torch.randn(5, 2)
    for a, b in zip(ours.evaluate_actions(obs, actions), theirs.evaluate_actions(obs, actions)):
        assert torch.equal(a, b)  # type: ignore[arg-type]
    # gSDE and separate extractors take ActorCriticPolicy's own code; gSDE's rollouts the NumPy one
    assert LeanMlpPolicy(*args, use_sde=True)._lean_layers is None
    assert LeanMlpPolicy(*args, use_sde=True)._numpy_layers is not None
    assert LeanMlpPolicy(*args, use_sde=True, squash_output=True)._numpy_layers is None
    assert LeanMlpPolicy(*args, share_features_extractor=False)._lean_layers is None


def _trpo_with_fused_adam(steps: int = 512) -> FastTRPO:
    return _small_trpo(steps, policy_kwargs={"optimizer_kwargs": {"fused": True}})


def test_the_direct_fused_adam_step_is_torch_optims_bit_for_bit(monkeypatch: pytest.MonkeyPatch) -> None:
    """Critic steps through _DirectFusedAdam equal optimizer.step()'s exactly: parameters and
    Adam's state after 512 steps (2 updates of 3 epochs of 3 minibatches)."""
    from sb3_latent_bonus.experiments import algorithms

    calls = []
    real_step = algorithms._DirectFusedAdam.step

    def counted(self: object) -> None:
        calls.append(1)
        real_step(self)  # type: ignore[arg-type]

    monkeypatch.setattr(algorithms._DirectFusedAdam, "step", counted)
    direct = _trpo_with_fused_adam()
    assert len(calls) == 2 * (3 * 3 - 1)  # 2 updates of 9 minibatch steps: all but the first of each
    monkeypatch.setattr(algorithms._DirectFusedAdam, "of", classmethod(lambda cls, *a: None))
    through_torch = _trpo_with_fused_adam()
    for (name, a), b in zip(direct.policy.state_dict().items(), through_torch.policy.state_dict().values()):
        assert torch.equal(a, b), name
    ours, theirs = direct.policy.optimizer.state_dict()["state"], through_torch.policy.optimizer.state_dict()["state"]
    assert ours.keys() == theirs.keys()
    for key in ours:
        for field in ("step", "exp_avg", "exp_avg_sq"):
            assert torch.equal(ours[key][field], theirs[key][field]), (key, field)


def test_the_direct_adam_step_is_only_taken_for_plain_fused_adam() -> None:
    from sb3_latent_bonus.experiments.algorithms import _DirectFusedAdam, _MLPCritic

    model = _trpo_with_fused_adam(256)
    critic = _MLPCritic.of(model.policy)
    assert critic is not None
    optimizer = model.policy.optimizer
    assert _DirectFusedAdam.of(optimizer, critic.parameters) is not None
    optimizer.param_groups[0]["amsgrad"] = True
    assert _DirectFusedAdam.of(optimizer, critic.parameters) is None
    optimizer.param_groups[0]["amsgrad"] = False
    handle = optimizer.register_step_post_hook(lambda *args: None)
    assert _DirectFusedAdam.of(optimizer, critic.parameters) is None  # hooks: torch.optim's own step
    handle.remove()
    plain = FastTRPO("MlpPolicy", _venv(), n_steps=64, device="cpu")  # torch's default (unfused) Adam
    plain_critic = _MLPCritic.of(plain.policy)
    assert plain_critic is not None
    assert _DirectFusedAdam.of(plain.policy.optimizer, plain_critic.parameters) is None


def _ppo(cls: type, steps: int = 512, policy: object = None, **kwargs: object) -> object:
    """A small PPO (4 envs x 64 steps, 3 epochs of minibatches of 100) trained ``steps`` steps."""
    from stable_baselines3.common.logger import configure

    from sb3_latent_bonus.experiments.algorithms import LeanMlpPolicy

    model = cls(
        policy or LeanMlpPolicy, _venv(), n_steps=64, batch_size=100, n_epochs=3, seed=0, device="cpu", **kwargs
    )
    model.set_logger(configure(None, []))
    model.learn(steps)
    return model


PPO_CASES = [
    {},
    {"ent_coef": 0.01, "clip_range_vf": 0.1, "vf_coef": 0.7},
    {"target_kl": 1e-5},  # stops early in the first epoch
    {"normalize_advantage": False, "max_grad_norm": 0.05, "policy_kwargs": {"activation_fn": torch.nn.ReLU}},
    {"policy_kwargs": {"optimizer_kwargs": {"fused": True}}},
]


@pytest.mark.parametrize("kwargs", PPO_CASES)
def test_fast_ppo_without_the_hand_gradient_is_sb3s_ppo_bit_for_bit(kwargs: dict[str, object]) -> None:
    from stable_baselines3 import PPO

    from sb3_latent_bonus.experiments.algorithms import FastPPO

    theirs = _ppo(PPO, **kwargs)
    ours = _ppo(FastPPO, manual_grad=False, lean_rollouts=False, **kwargs)
    for (name, a), b in zip(ours.policy.state_dict().items(), theirs.policy.state_dict().values()):  # type: ignore[attr-defined]
        assert torch.equal(a, b), name
    assert ours.logger.name_to_value == theirs.logger.name_to_value  # type: ignore[attr-defined]
    if "target_kl" in kwargs:
        assert theirs._n_updates == 2  # type: ignore[attr-defined]  # one epoch per update: it did stop early


@pytest.mark.parametrize("kwargs", PPO_CASES)
def test_fast_ppos_hand_gradient_takes_autograds_steps(kwargs: dict[str, object]) -> None:
    from stable_baselines3 import PPO

    from sb3_latent_bonus.experiments.algorithms import FastPPO

    theirs = _ppo(PPO, **kwargs)
    ours = _ppo(FastPPO, **kwargs)
    for (name, a), b in zip(ours.policy.state_dict().items(), theirs.policy.state_dict().values()):  # type: ignore[attr-defined]
        torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-5, msg=name)
    for key, value in theirs.logger.name_to_value.items():  # type: ignore[attr-defined]
        assert ours.logger.name_to_value[key] == pytest.approx(value, rel=1e-3, abs=1e-6), key  # type: ignore[attr-defined]


@pytest.mark.parametrize("activation", [torch.nn.Tanh, torch.nn.ReLU])
@pytest.mark.parametrize("clip_range_vf", [None, 0.05])
def test_the_hand_written_ppo_gradient_is_autograds_on_one_minibatch(activation: type, clip_range_vf: object) -> None:
    """Ratios inside and outside the clip range (both signs of advantage), a clipped value
    difference, an entropy bonus: every parameter's gradient equals autograd's to rounding."""
    import torch.nn.functional as F

    from sb3_latent_bonus.experiments.algorithms import (
        FastPPO,
        LeanMlpPolicy,
        _clipped_surrogate_grad,
        _GaussianMLPGrad,
    )

    model = FastPPO(LeanMlpPolicy, _venv(), n_steps=64, device="cpu", policy_kwargs={"activation_fn": activation})
    policy = model.policy
    torch.manual_seed(3)
    obs, actions = torch.randn(41, 18), torch.randn(41, 2)
    advantages, returns, old_values = torch.randn(41), torch.randn(41), torch.randn(41)
    with torch.no_grad():
        _, log_prob, _ = policy.evaluate_actions(obs, actions)
    old_log_prob = log_prob + 0.4 * torch.randn(41)  # many ratios outside [0.8, 1.2]
    ent_coef, vf_coef, low, high = 0.03, 0.5, 0.8, 1.2

    def loss_terms(values: torch.Tensor, log_prob: torch.Tensor) -> tuple[torch.Tensor, ...]:
        ratio = torch.exp(log_prob - old_log_prob)
        loss_1, loss_2 = advantages * ratio, advantages * torch.clamp(ratio, low, high)
        pred = values if clip_range_vf is None else old_values + torch.clamp(values - old_values, -0.05, 0.05)
        return ratio, loss_1, loss_2, pred

    values, log_prob, entropy = policy.evaluate_actions(obs, actions)
    ratio, loss_1, loss_2, pred = loss_terms(values.flatten(), log_prob)
    assert ((ratio < low) | (ratio > high)).any() and ((ratio > low) & (ratio < high)).any()
    loss = -torch.min(loss_1, loss_2).mean() - ent_coef * entropy.mean() + vf_coef * F.mse_loss(returns, pred)
    policy.zero_grad()
    loss.backward()
    expected = {name: p.grad.clone() for name, p in policy.named_parameters()}  # type: ignore[union-attr]

    grad = _GaussianMLPGrad.of(policy)
    assert grad is not None
    grad.allocate_grads()
    with torch.no_grad():
        values, log_prob, entropy, cache = grad.evaluate(obs, actions)
        ratio, loss_1, loss_2, pred = loss_terms(values.flatten(), log_prob)
        g_values = vf_coef * 2.0 / 41 * (pred - returns)
        if clip_range_vf is not None:
            diff = values.flatten() - old_values
            g_values = g_values * ((diff >= -0.05) & (diff <= 0.05))
        g_log_prob = _clipped_surrogate_grad(loss_1, loss_2, ratio, advantages, low, high)
        grad.set_grad(cache, g_log_prob, g_values, -ent_coef)
    for name, p in policy.named_parameters():
        torch.testing.assert_close(p.grad, expected[name], rtol=1e-5, atol=1e-6, msg=name)


def test_the_lean_evaluation_is_evaluate_actions_bit_for_bit() -> None:
    from sb3_latent_bonus.experiments.algorithms import FastPPO, LeanMlpPolicy, _GaussianMLPGrad

    policy = FastPPO(LeanMlpPolicy, _venv(), n_steps=64, device="cpu").policy
    grad = _GaussianMLPGrad.of(policy)
    assert grad is not None
    obs, actions = torch.randn(9, 18), torch.randn(9, 2)
    with torch.no_grad():
        ours = grad.evaluate(obs, actions)[:3]
        theirs = policy.evaluate_actions(obs, actions)
    for a, b in zip(ours, theirs):
        assert torch.equal(a, b)  # type: ignore[arg-type]


def test_fast_ppo_falls_back_to_autograd_for_other_policies() -> None:
    from stable_baselines3 import PPO

    from sb3_latent_bonus.experiments.algorithms import FastPPO, LeanMlpPolicy, _GaussianMLPGrad

    assert _GaussianMLPGrad.of(FastPPO("MlpPolicy", _venv(), n_steps=64, device="cpu").policy) is None
    gsde = FastPPO(LeanMlpPolicy, _venv(), n_steps=64, device="cpu", use_sde=True)
    assert _GaussianMLPGrad.of(gsde.policy) is None
    # a discrete action space: autograd, SB3's steps bit for bit
    from stable_baselines3.common.env_util import make_vec_env

    def cartpole(cls: type, **kwargs: object) -> dict[str, torch.Tensor]:
        model = cls(
            "MlpPolicy",
            make_vec_env("CartPole-v1", n_envs=2, seed=0),
            n_steps=64,
            batch_size=64,
            n_epochs=2,
            seed=0,
            device="cpu",
            **kwargs,
        )
        model.learn(256)
        return model.policy.state_dict()

    theirs, ours = cartpole(PPO), cartpole(FastPPO)
    for name, value in theirs.items():
        assert torch.equal(ours[name], value), name


def test_the_direct_clip_and_adam_steps_are_torchs_bit_for_bit(monkeypatch: pytest.MonkeyPatch) -> None:
    from sb3_latent_bonus.experiments import algorithms

    fused = {"policy_kwargs": {"optimizer_kwargs": {"fused": True}}}
    direct = _ppo(algorithms.FastPPO, **fused)
    monkeypatch.setattr(algorithms._DirectFusedAdam, "of", classmethod(lambda cls, *a: None))
    monkeypatch.setattr(algorithms, "_clip_grad_norm", torch.nn.utils.clip_grad_norm_)
    through_torch = _ppo(algorithms.FastPPO, **fused)
    for (name, a), b in zip(direct.policy.state_dict().items(), through_torch.policy.state_dict().values()):  # type: ignore[attr-defined]
        assert torch.equal(a, b), name


@pytest.mark.parametrize("max_norm", [1e-3, 1e3])
def test_the_direct_gradient_clip_is_torchs_bit_for_bit(max_norm: float) -> None:
    from sb3_latent_bonus.experiments.algorithms import _clip_grad_norm

    torch.manual_seed(0)
    params = [torch.nn.Parameter(torch.randn(5, 3)) for _ in range(3)]
    copies = [torch.nn.Parameter(p.detach().clone()) for p in params]
    for p, c in zip(params, copies):
        p.grad = torch.randn_like(p)
        c.grad = p.grad.clone()
    before = params[0].grad.clone()  # type: ignore[union-attr]
    _clip_grad_norm(params, max_norm)
    torch.nn.utils.clip_grad_norm_(copies, max_norm)
    for p, c in zip(params, copies):
        assert torch.equal(p.grad, c.grad)  # type: ignore[arg-type]
    assert torch.equal(params[0].grad, before) == (max_norm > 1)  # type: ignore[arg-type]  # clipped only when small


class _LocalsProbe(BaseCallback):
    """Keeps the types of the rollout's ``values`` and ``log_probs`` locals; stops the rollout
    after ``stop_after`` steps if given."""

    def __init__(self, stop_after: int | None = None) -> None:
        super().__init__()
        self.seen: set[type] = set()
        self.stop_after = stop_after

    def _on_step(self) -> bool:
        self.seen |= {type(self.locals["values"]), type(self.locals["log_probs"])}
        return self.stop_after is None or self.n_calls < self.stop_after


def _set_up(
    algo: str, lean: bool = True, policy: object = None, callbacks: Sequence[BaseCallback] = (), **kwargs: object
) -> tuple[Any, BaseCallback]:
    """A model of 4 envs x 128 steps set up to learn (its first observation drawn)."""
    from stable_baselines3.common.callbacks import CallbackList

    from sb3_latent_bonus.experiments.algorithms import FastPPO, LeanMlpPolicy

    cls = FastTRPO if algo == "trpo" else FastPPO
    model = cls(policy or LeanMlpPolicy, _venv(), n_steps=128, seed=0, device="cpu", lean_rollouts=lean, **kwargs)
    _, callback = model._setup_learn(512, callback=CallbackList(list(callbacks)))
    callback.on_training_start(locals(), globals())
    return model, callback


def _one_rollout(
    algo: str,
    lean: bool,
    probe: BaseCallback | None = None,
    model_kwargs: dict[str, Any] | None = None,
    **policy_kwargs: object,
) -> tuple[Any, bool]:
    """One rollout of 4 envs x 128 steps (each env's 100-step episode ends by its time limit,
    so the bootstrap runs) from the same seed, with the action-entropy bonus reading the
    ``log_probs`` local; returns the model and what ``collect_rollouts`` returned."""
    from sb3_latent_bonus.callbacks import ActionEntropyBonusCallback

    model_kwargs = dict(model_kwargs or {})
    policy_kwargs = {**policy_kwargs, **model_kwargs.pop("policy_kwargs", {})}
    callbacks = [ActionEntropyBonusCallback(beta=0.5), *([probe] if probe is not None else [])]
    model, callback = _set_up(algo, lean, callbacks=callbacks, policy_kwargs=policy_kwargs, **model_kwargs)
    if model.use_sde:  # a gSDE std that differs per entry, on both sides of 0 (expln's two branches)
        with torch.no_grad():
            log_std = model.policy.log_std
            log_std.add_(0.6 * torch.randn(log_std.shape, generator=torch.Generator().manual_seed(3)))
    complete = model.collect_rollouts(model.env, callback, model.rollout_buffer, 128)  # type: ignore[attr-defined]
    return model, complete


_GSDE = [
    {},
    {"use_sde": True, "sde_sample_freq": 16},  # one noise matrix per env, drawn every 16 steps
    {"use_sde": True, "sde_sample_freq": -1},  # drawn once per rollout
    {"use_sde": True, "sde_sample_freq": 8, "policy_kwargs": {"full_std": False}},  # one std per feature
    {"use_sde": True, "sde_sample_freq": 8, "policy_kwargs": {"use_expln": True}},
]


@pytest.mark.parametrize("algo", ["trpo", "ppo"])
@pytest.mark.parametrize("activation", [torch.nn.Tanh, torch.nn.ReLU])
@pytest.mark.parametrize("gsde", _GSDE)
def test_the_lean_rollouts_fill_the_buffer_as_sb3s_collect_rollouts(
    algo: str, activation: type, gsde: dict[str, Any]
) -> None:
    import numpy as np

    theirs, _ = _one_rollout(algo, lean=False, model_kwargs=gsde, activation_fn=activation)
    probe = _LocalsProbe()
    ours, complete = _one_rollout(algo, lean=True, probe=probe, model_kwargs=gsde, activation_fn=activation)
    assert ours._lean_applies(ours.rollout_buffer)  # type: ignore[attr-defined]
    assert complete
    a, b = ours.rollout_buffer, theirs.rollout_buffer  # type: ignore[attr-defined]
    assert a.full and a.pos == b.pos == 128
    for name in (
        "observations",
        "actions",
        "rewards",
        "episode_starts",
        "values",
        "log_probs",
        "advantages",
        "returns",
    ):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-5, atol=1e-5, err_msg=name)
    assert b.episode_starts[100:].any()  # episodes ended inside the rollout (time limit: bootstrapped)
    np.testing.assert_allclose(ours._last_obs, theirs._last_obs, atol=1e-5)  # type: ignore[attr-defined]
    assert ours.num_timesteps == theirs.num_timesteps == 512  # type: ignore[attr-defined]
    assert len(ours.ep_info_buffer) == len(theirs.ep_info_buffer) == 4  # type: ignore[attr-defined]
    assert probe.seen == {torch.Tensor}  # as SB3's: values and log_probs are tensors for callbacks


@pytest.mark.parametrize("rows", [1, 3, 4])
def test_the_numpy_gsde_actions_use_the_noise_matrix_sb3_picks(rows: int) -> None:
    """gSDE in NumPy: one row, or a count of rows other than the envs', takes the single
    exploration matrix, one row per env takes that env's (SB3's get_noise); the actions and
    log-probabilities are the policy's own forward pass's to float rounding."""
    import numpy as np

    from sb3_latent_bonus.experiments.algorithms import _NumpyActorCritic

    model, _ = _set_up("trpo", use_sde=True)
    model.policy.reset_noise(4)
    obs = np.random.default_rng(0).normal(size=(rows, 18)).astype(np.float32)
    actions, values, log_prob = _NumpyActorCritic(model.policy).act(obs)
    with torch.no_grad():
        expected = model.policy(torch.as_tensor(obs))
    for got, want in zip((actions, values, log_prob), expected):
        np.testing.assert_allclose(got.reshape(want.shape), want.numpy(), rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("gsde", [{}, {"use_sde": True, "sde_sample_freq": 4}])
def test_the_lean_rollouts_learn_as_sb3s_collect_rollouts(gsde: dict[str, Any]) -> None:
    from sb3_latent_bonus.experiments.algorithms import LeanMlpPolicy

    theirs = _learnt(FastTRPO, LeanMlpPolicy, batch_size=128, lean_rollouts=False, **gsde)
    ours = _learnt(FastTRPO, LeanMlpPolicy, batch_size=128, **gsde)
    for name, value in theirs.items():
        torch.testing.assert_close(ours[name], value, rtol=1e-4, atol=1e-5, msg=name)


def test_the_lean_rollouts_stop_when_a_callback_says_so() -> None:
    model, complete = _one_rollout("trpo", lean=True, probe=_LocalsProbe(stop_after=3))
    assert not complete and model.num_timesteps == 12  # type: ignore[attr-defined]


@pytest.mark.parametrize(
    ("policy", "kwargs"),
    [("MlpPolicy", {}), (None, {"use_sde": True, "policy_kwargs": {"squash_output": True}}), (None, {"lean": False})],
)
def test_other_policies_and_settings_take_sb3s_collect_rollouts(policy: object, kwargs: dict[str, object]) -> None:
    lean, _ = _set_up("trpo")
    assert lean._lean_applies(lean.rollout_buffer)  # type: ignore[attr-defined]
    other, _ = _set_up("trpo", policy=policy, **kwargs)
    assert not other._lean_applies(other.rollout_buffer)  # type: ignore[attr-defined]


@pytest.mark.parametrize("activation", [torch.nn.Tanh, torch.nn.ReLU])
@pytest.mark.parametrize("train_log_std", [False, True])
@pytest.mark.parametrize(
    "gsde",
    [{}, {"use_sde": True}, {"use_sde": True, "policy_kwargs": {"full_std": False, "log_std_init": -1.0}}],
    ids=["gaussian", "gsde", "gsde-one-std-per-feature"],
)
def test_the_hand_written_imitation_gradient_is_autograds(
    activation: type, train_log_std: bool, gsde: dict[str, Any]
) -> None:
    """Self-imitation's clipped negative log-likelihood, some of it above the clip: the same
    loss as autograd's and, for every actor parameter, the same gradient to rounding; the
    critic's gradients (and ``log_std``'s unless fitted) are left alone. With gSDE too (the
    log-probability under SB3's StateDependentNoiseDistribution, its std a matrix)."""
    from sb3_latent_bonus.experiments.algorithms import FastPPO, LeanMlpPolicy

    policy_kwargs = {"activation_fn": activation, **gsde.get("policy_kwargs", {})}
    model = FastPPO(
        LeanMlpPolicy,
        _venv(),
        n_steps=64,
        device="cpu",
        use_sde=gsde.get("use_sde", False),
        policy_kwargs=policy_kwargs,
    )
    policy = model.policy
    torch.manual_seed(4)
    if gsde:  # a log_std that differs per entry, so that its gradient's layout is tested
        with torch.no_grad():
            policy.log_std.add_(0.3 * torch.randn_like(policy.log_std))
    obs, actions = torch.randn(37, 18), 3 * torch.randn(37, 2)
    max_nlogp = 6.0 if not gsde else float(torch.median(-policy.get_distribution(obs).log_prob(actions).detach()))
    nlogp = -policy.get_distribution(obs).log_prob(actions)
    assert (nlogp > max_nlogp).any() and (nlogp < max_nlogp).any()
    policy.zero_grad(set_to_none=True)
    expected_loss = torch.clamp(nlogp, max=max_nlogp).mean()
    expected_loss.backward()
    expected = {name: p.grad.clone() for name, p in policy.named_parameters() if p.grad is not None}  # type: ignore[union-attr]
    policy.zero_grad(set_to_none=True)

    loss = policy.imitation_grad_(obs, actions, max_nlogp, train_log_std)  # type: ignore[operator]
    assert loss is not None
    torch.testing.assert_close(loss, expected_loss.detach(), rtol=1e-6, atol=0)
    written = {name for name, p in policy.named_parameters() if p.grad is not None}
    actor = {name for name in expected if name.startswith(("mlp_extractor.policy_net", "action_net"))}
    assert written == actor | ({"log_std"} if train_log_std else set())
    for name, p in policy.named_parameters():
        if name in written:
            torch.testing.assert_close(p.grad, expected[name], rtol=1e-5, atol=1e-6, msg=name)


def test_self_imitation_with_the_lean_policy_takes_autograds_steps(monkeypatch: pytest.MonkeyPatch) -> None:
    """A FastPPO run on the pusher with self-imitation: the hand-written step gradient leads to
    the same imitation losses and weights as autograd's (the fallback, forced here) to
    rounding; off the lean path the hook declines and autograd runs."""
    import numpy as np
    from stable_baselines3.common.logger import configure

    from sb3_latent_bonus.callbacks import SelfImitationCallback
    from sb3_latent_bonus.experiments.algorithms import FastPPO, LeanMlpPolicy

    def imitated(manual: bool) -> tuple[list[float], dict[str, torch.Tensor]]:
        model = FastPPO(LeanMlpPolicy, _venv(), n_steps=64, batch_size=128, seed=0, device="cpu")
        model.set_logger(configure(None, []))
        sil = SelfImitationCallback(n_updates=0, batch_size=32, seed=1, train_log_std=True)
        model.learn(256, callback=sil)
        rng = np.random.default_rng(5)  # the same stored transitions in both runs
        sil.observations = list(rng.normal(size=(100, 18)).astype(np.float32))
        sil.actions = list(rng.normal(size=(100, 2)).astype(np.float32))
        sil.n_updates = 8
        hand_written, calls = LeanMlpPolicy.imitation_grad_, []

        def hook(*args: Any) -> torch.Tensor | None:
            calls.append(1)
            return hand_written(*args) if manual else None

        monkeypatch.setattr(LeanMlpPolicy, "imitation_grad_", hook)
        losses = [sil.update() for _ in range(3)]
        monkeypatch.undo()
        assert len(calls) == 24  # the callback asked the policy at every step
        assert all(p.grad is None for p in model.policy.parameters())
        return losses, {k: v.clone() for k, v in model.policy.state_dict().items()}  # type: ignore[misc]

    (ours, our_weights), (theirs, their_weights) = imitated(True), imitated(False)
    assert ours == pytest.approx(theirs, rel=1e-5)
    for key, value in their_weights.items():
        torch.testing.assert_close(our_weights[key], value, rtol=1e-4, atol=1e-6, msg=key)

    other = FastPPO(LeanMlpPolicy, _venv(), n_steps=64, device="cpu", policy_kwargs={"share_features_extractor": False})
    assert other.policy.imitation_grad_(torch.zeros(2, 18), torch.zeros(2, 2), 5.0, False) is None  # type: ignore[operator]
    expln = FastPPO(LeanMlpPolicy, _venv(), n_steps=64, device="cpu", use_sde=True, policy_kwargs={"use_expln": True})
    assert expln.policy.imitation_grad_(torch.zeros(2, 18), torch.zeros(2, 2), 5.0, False) is None  # type: ignore[operator]


class _GaussianAtStart(BaseCallback):
    """Turns the gSDE policy into a Gaussian one when the rollout starts, as
    ``GaussianOnSuccess`` does after a success (here: on fixed observations)."""

    def _on_step(self) -> bool:
        return True

    def _on_rollout_start(self) -> None:
        import numpy as np

        from sb3_latent_bonus.callbacks import sde_to_gaussian

        sde_to_gaussian(self.model, np.random.default_rng(0).normal(size=(16, 18)).astype(np.float32))


@pytest.mark.parametrize("algo", ["trpo", "ppo"])
def test_the_lean_paths_follow_a_distribution_changed_at_the_rollout_start(algo: str) -> None:
    """A callback replaces gSDE by a Gaussian in on_rollout_start, after the NumPy rollouts
    chose their path: the rollout is drawn from the Gaussian, as SB3's collect_rollouts draws
    it, and the policy's lean forward, evaluate_actions and imitation gradient are the
    Gaussian's."""
    import numpy as np

    from sb3_latent_bonus.experiments.algorithms import _GaussianMLPGrad

    gsde = {"use_sde": True, "sde_sample_freq": 16}
    theirs, _ = _one_rollout(algo, lean=False, probe=_GaussianAtStart(), model_kwargs=gsde)
    ours, complete = _one_rollout(algo, lean=True, probe=_GaussianAtStart(), model_kwargs=gsde)
    assert complete and not ours.use_sde
    for name in ("actions", "values", "log_probs", "returns"):
        np.testing.assert_allclose(
            getattr(ours.rollout_buffer, name), getattr(theirs.rollout_buffer, name), rtol=1e-5, atol=1e-5
        )
    policy = ours.policy
    assert policy._lean_layers is not None and isinstance(policy._imitation_grad, _GaussianMLPGrad)
    obs = torch.as_tensor(ours.rollout_buffer.observations[:5, 0])
    actions = torch.as_tensor(ours.rollout_buffer.actions[:5, 0])
    _, log_prob, _ = policy.evaluate_actions(obs, actions)
    with torch.no_grad():
        expected = policy.get_distribution(obs).log_prob(actions)
    torch.testing.assert_close(log_prob.detach(), expected)
    np.testing.assert_allclose(ours.rollout_buffer.log_probs[:5, 0], expected.numpy(), rtol=1e-5, atol=1e-5)


class _EluActorAtStart(BaseCallback):
    """Replaces the actor's hidden layers by one ELU layer (which the lean paths do not know) in
    on_rollout_start, after the NumPy rollouts chose their path."""

    def _on_step(self) -> bool:
        return True

    def _on_rollout_start(self) -> None:
        policy = self.model.policy
        policy.mlp_extractor.policy_net = torch.nn.Sequential(torch.nn.Linear(18, 64), torch.nn.ELU())
        policy.distribution_changed()
        assert policy._numpy_layers is None


def test_the_lean_rollouts_refuse_a_policy_changed_at_the_rollout_start() -> None:
    with pytest.raises(RuntimeError, match="pass lean_rollouts=False"):
        _one_rollout("trpo", lean=True, probe=_EluActorAtStart())
    model, complete = _one_rollout("trpo", lean=False, probe=_EluActorAtStart())
    assert complete and model.rollout_buffer.full  # SB3's own rollouts run on


def test_fast_trpo_learns_on_after_gaussian_on_success() -> None:
    from sb3_latent_bonus import GaussianOnSuccess
    from sb3_latent_bonus.experiments.algorithms import LeanMlpPolicy

    venv = make_vec_env(slb.ENV_ID, n_envs=4, seed=0, env_kwargs={"task_id": 2_000_000, "reward_type": "binary"})
    model = FastTRPO(LeanMlpPolicy, venv, n_steps=64, batch_size=128, seed=0, device="cpu", use_sde=True)
    switch = GaussianOnSuccess(reward_threshold=-1.0)  # every episode "succeeds": the switch after the first
    model.learn(1024, callback=switch)
    assert switch.switched_at == 512 and not model.use_sde  # 4 envs x 64 steps: the first episodes end at 400
    assert torch.isfinite(model.policy.log_std).all() and model.policy.log_std.shape == (2,)
