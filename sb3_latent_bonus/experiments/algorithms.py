"""The algorithms the experiments train: a faster TRPO and a faster PPO, with a leaner MLP policy.

:class:`FastTRPO` is sb3-contrib's ``TRPO`` with these changes to its update, found by
profiling the ``paper`` preset on 2 cores (docs: "Experiments", *Throughput*):

1. The Fisher-vector products of the conjugate gradient use every ``fisher_subsample``-th
   sample of the batch (5 by default), as OpenAI Baselines' TRPO does (after Schulman's thesis,
   pp. 40-42). The policy gradient, the line search and its KL check still use the
   whole batch, so only the curvature estimate is subsampled. With ``fisher_subsample=1`` the
   update is sb3-contrib's.
2. The gradients of the KL and of the surrogate objective with respect to all actor
   parameters are computed in one backward pass each (sb3-contrib runs one per parameter
   tensor).
3. The critic's minibatch steps index the flattened rollout directly, as tensors made once per
   rollout, instead of building every minibatch's six tensors through the rollout buffer's
   generator. They draw the same permutations from NumPy's global generator, so with
   ``manual_critic_grad=False`` they take sb3-contrib's steps bit for bit (tested).
4. For SB3's MLP critics (``MlpPolicy``: Linear layers with Tanh or ReLU after a parameter-free
   flatten) the critic's gradients are written out by hand (``manual_critic_grad=True``, the
   default): the same mean-squared-error gradient autograd computes, without building a graph
   per minibatch (equal to autograd's to float rounding, tested). Other critics use autograd.
   The gradients are written into the same tensors every step, and with a plain fused Adam (the
   presets' optimizer) each step after an update's first calls the two operations
   ``optimizer.step()`` ends in directly (``_DirectFusedAdam``: the same update bit for bit,
   tested), without ``torch.optim``'s per-call dispatch.

:class:`LeanMlpPolicy` is SB3's ``MlpPolicy`` (an ``ActorCriticPolicy``) whose ``forward`` and
``evaluate_actions`` run the same tensor operations in the same order, with the same random
draws, without building ``nn.Module`` calls and ``torch.distributions`` objects for each call:
a run with it takes SB3's steps bit for bit (tested), at less Python overhead per rollout step.
Every run of the experiments (PPO and TRPO) uses it.

:class:`FastPPO` is SB3's ``PPO`` whose update does the same for PPO's loss (since 0.4; a
profile of a ``paper-ppo`` run put half of it in ``train()``, a third of that in autograd's
backward pass): minibatches indexed from the flattened rollout, the gradient of the whole loss
written out by hand for :class:`LeanMlpPolicy` (autograd's to float rounding, tested), the
gradient clip and the fused Adam step called directly (bit for bit, tested). With
``manual_grad=False`` its update is SB3's bit for bit. :class:`LeanMlpPolicy` also writes the
gradient of self-imitation's steps out by hand (``imitation_grad_``, the hook
:class:`~sb3_latent_bonus.callbacks.SelfImitationCallback` calls; autograd's to float rounding,
tested), for its diagonal Gaussian and for gSDE (:class:`_SDEActorGrad`): the ``paper-ppo``
grids take 256 of those steps after every update.

Both collect their rollouts through :class:`_LeanRollouts` (since 0.4, ``lean_rollouts=True``):
SB3's ``collect_rollouts`` step for step, with :class:`LeanMlpPolicy`'s forward pass run in
NumPy on views of its parameters and the rollout buffer written directly. A profile put the
policy's forward pass at 16% of a TRPO preset run, most of it torch's per-operation overhead
on 8 observations. The actions, values and log-probabilities are torch's to float rounding
(not bit for bit: NumPy's matrix products and ``tanh`` are other kernels; tested), from the
same draws of torch's generator. Since 0.4 this includes policies with gSDE (``use_sde=True``,
without squashing): the noise matrices are the ones SB3's ``reset_noise`` draws, at the same
steps (a profile of a gSDE TRPO run put 63% of it in SB3's ``collect_rollouts``).
"""

from __future__ import annotations

import copy
import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch as th
from sb3_contrib import TRPO
from stable_baselines3 import PPO
from stable_baselines3.common.distributions import (
    DiagGaussianDistribution,
    StateDependentNoiseDistribution,
    kl_divergence,
)
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.utils import explained_variance
from stable_baselines3.common.vec_env import VecEnv
from torch import nn
from torch.nn import functional as F


class _NumpyActorCritic:
    """:class:`LeanMlpPolicy`'s lean forward pass in NumPy (float32) on views of its parameters,
    for the rollout steps, where torch's per-operation overhead on 8 observations costs more
    than the arithmetic. The same operations in the same order as ``LeanMlpPolicy.forward``
    and the same draw from torch's generator, so the same actions, values and log-probabilities
    to float rounding (NumPy's matrix products and ``tanh`` are not torch's kernels; tested).
    The views share memory with the parameters; make a new one after an update that re-seats a
    parameter's ``.data`` (TRPO's line search does).
    """

    def __init__(self, policy: LeanMlpPolicy) -> None:
        if policy._numpy_layers is None:
            raise ValueError("_NumpyActorCritic needs LeanMlpPolicy's lean layers")
        pi_layers, vf_layers = policy._numpy_layers
        action_net, value_net = policy._lean_heads
        self.pi = [(_array(lin.weight).T, _array(lin.bias), act is th.tanh) for lin, act in pi_layers]
        self.vf = [(_array(lin.weight).T, _array(lin.bias), act is th.tanh) for lin, act in vf_layers]
        self.action_head = (_array(action_net.weight).T, _array(action_net.bias))
        self.value_head = (_array(value_net.weight).T, _array(value_net.bias))
        self.log_std = _array(policy.log_std)
        dist = policy.action_dist
        self.sde: StateDependentNoiseDistribution | None = (
            dist if isinstance(dist, StateDependentNoiseDistribution) else None
        )

    @staticmethod
    def _hidden(x: np.ndarray, layers: list[tuple[np.ndarray, np.ndarray, bool]]) -> np.ndarray:
        for weight_t, bias, tanh in layers:
            x = x @ weight_t + bias
            x = np.tanh(x) if tanh else np.maximum(x, np.float32(0.0))
        return x

    def values(self, obs: np.ndarray) -> np.ndarray:
        """V(obs), shape ``(n, 1)``."""
        weight_t, bias = self.value_head
        return self._hidden(_features(obs), self.vf) @ weight_t + bias

    def act(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A sampled action, V(obs) and the action's log-probability for each row of ``obs``."""
        x = _features(obs)
        weight_t, bias = self.action_head
        latent = self._hidden(x, self.pi)
        mean = latent @ weight_t + bias
        values = self.values(x)
        if self.sde is not None:
            actions, log_prob = self._sde_act(latent, mean, self.sde)
            return actions, values, log_prob
        std = np.ones_like(mean) * np.exp(self.log_std)
        noise = th.empty(mean.shape, dtype=th.float32).normal_().numpy()  # Normal.rsample's draw
        actions = mean + noise * std
        log_prob = (-((actions - mean) ** 2) / (2 * std**2) - np.log(std) - _LOG_SQRT_2PI).sum(axis=1)
        return actions, values, log_prob

    def _sde_act(
        self, latent: np.ndarray, mean: np.ndarray, dist: StateDependentNoiseDistribution
    ) -> tuple[np.ndarray, np.ndarray]:
        """gSDE's sampled actions and their log-probabilities, as SB3's
        ``StateDependentNoiseDistribution`` computes them: the noise ``latent @ exploration
        matrix`` (one matrix per row where there is one per env, as ``reset_noise(n_envs)``
        draws them, else the single one), the Gaussian's variance ``latent**2 @ std**2 +
        epsilon``. It draws nothing: the matrices are those the policy's last ``reset_noise``
        drew. ``get_std`` is written out in NumPy: calling the distribution's own (torch) made
        this forward pass about 58 -> 75 us per call on 4 observations (an ad hoc timing)."""
        log_std = self.log_std
        if dist.use_expln:  # get_std's expln: exp below 0, log1p(x) + 1 above
            safe = log_std * (log_std > 0) + np.float32(dist.epsilon)
            std = np.exp(log_std) * (log_std <= 0) + (np.log1p(safe) + np.float32(1.0)) * (log_std > 0)
        else:
            std = np.exp(log_std)
        if not dist.full_std:
            std = np.ones((latent.shape[1], mean.shape[1]), dtype=np.float32) * std
        matrices = _array(dist.exploration_matrices)
        if len(latent) == 1 or len(latent) != len(matrices):
            noise = latent @ _array(dist.exploration_mat)
        else:
            noise = np.matmul(latent[:, None, :], matrices)[:, 0, :]
        actions = mean + noise
        scale = np.sqrt((latent**2) @ (std**2) + np.float32(dist.epsilon))
        log_prob = (-((actions - mean) ** 2) / (2 * scale**2) - np.log(scale) - _LOG_SQRT_2PI).sum(axis=1)
        return actions, log_prob


def _array(param: th.Tensor) -> np.ndarray:
    """A NumPy view of a CPU parameter's storage."""
    return param.detach().numpy()


def _features(obs: np.ndarray) -> np.ndarray:
    """``obs.float().flatten(1)`` of ``LeanMlpPolicy``'s lean path."""
    obs = np.asarray(obs, dtype=np.float32)
    return obs.reshape(obs.shape[0], -1)


class _LeanRollouts:
    """``collect_rollouts`` of SB3's ``OnPolicyAlgorithm`` with the policy's forward pass in
    NumPy (:class:`_NumpyActorCritic`) and the rollout buffer filled directly: the same steps,
    callbacks, ``locals`` (``values`` and ``log_probs`` as CPU tensors), info buffer, time-limit
    bootstrap, GAE and gSDE's ``reset_noise`` calls. Used where it applies
    (``lean_rollouts=True``, :class:`LeanMlpPolicy`'s MLP layers with a diagonal Gaussian or
    gSDE, a Box action space without squashing, a plain ``RolloutBuffer``, NumPy observations,
    CPU); anything else runs SB3's own ``collect_rollouts``.
    """

    lean_rollouts: bool = True

    def _lean_applies(self, rollout_buffer: Any) -> bool:
        """Whether the NumPy rollouts apply to this algorithm, its policy and ``rollout_buffer``
        as they are now (the conditions in the class docs)."""
        from gymnasium import spaces
        from stable_baselines3.common.buffers import RolloutBuffer

        policy = getattr(self, "policy", None)
        return bool(
            self.lean_rollouts
            and isinstance(policy, LeanMlpPolicy)
            and getattr(policy, "_numpy_layers", None) is not None
            and not policy.squash_output
            and isinstance(self.action_space, spaces.Box)  # type: ignore[attr-defined]
            and type(rollout_buffer) is RolloutBuffer
            and isinstance(self._last_obs, np.ndarray)  # type: ignore[attr-defined]
            and self.device.type == "cpu"  # type: ignore[attr-defined]
        )

    def collect_rollouts(self, env: VecEnv, callback: Any, rollout_buffer: Any, n_rollout_steps: int) -> bool:
        """Fill ``rollout_buffer`` with ``n_rollout_steps`` steps of every env (SB3's contract)."""
        if not self._lean_applies(rollout_buffer):
            return super().collect_rollouts(env, callback, rollout_buffer, n_rollout_steps)  # type: ignore[misc]
        algo: Any = self
        algo.policy.set_training_mode(False)
        n_steps = 0
        rollout_buffer.reset()
        if algo.use_sde:  # gSDE's noise, drawn where SB3's collect_rollouts draws it
            algo.policy.reset_noise(env.num_envs)
        callback.on_rollout_start()
        # the NumPy views are taken after on_rollout_start: a callback may have changed the
        # policy's distribution there (GaussianOnSuccess)
        if not self._lean_applies(rollout_buffer):
            raise RuntimeError(
                "a callback's on_rollout_start changed the algorithm or its policy so that the NumPy "
                "rollouts no longer apply (they need a LeanMlpPolicy with MLP layers and a diagonal Gaussian or gSDE, "
                "a Box action space without squashing, a plain RolloutBuffer, NumPy observations, CPU); "
                "pass lean_rollouts=False to the algorithm"
            )
        net = _NumpyActorCritic(algo.policy)
        low, high = algo.action_space.low, algo.action_space.high
        gamma = np.float32(algo.gamma)
        n_envs = rollout_buffer.n_envs
        dones = np.zeros(n_envs, dtype=bool)
        new_obs = algo._last_obs
        while n_steps < n_rollout_steps:
            if algo.use_sde and algo.sde_sample_freq > 0 and n_steps % algo.sde_sample_freq == 0:
                algo.policy.reset_noise(env.num_envs)
            obs = algo._last_obs
            actions, values_np, log_probs_np = net.act(obs)
            values, log_probs = th.from_numpy(values_np), th.from_numpy(log_probs_np)
            clipped_actions = np.clip(actions, low, high)
            new_obs, rewards, dones, infos = env.step(clipped_actions)
            algo.num_timesteps += env.num_envs
            callback.update_locals(locals())
            if not callback.on_step():
                return False
            algo._update_info_buffer(infos, dones)
            n_steps += 1
            for idx in np.flatnonzero(dones):  # time-limit bootstrap (SB3's GitHub issue #633)
                info = infos[idx]
                terminal_obs = info.get("terminal_observation")
                if terminal_obs is not None and info.get("TimeLimit.truncated", False):
                    rewards[idx] += gamma * net.values(np.asarray(terminal_obs)[None])[0, 0]
            pos = rollout_buffer.pos  # RolloutBuffer.add, without its tensor round trips
            rollout_buffer.observations[pos] = obs
            rollout_buffer.actions[pos] = actions.reshape(n_envs, rollout_buffer.action_dim)
            rollout_buffer.rewards[pos] = rewards
            rollout_buffer.episode_starts[pos] = algo._last_episode_starts
            rollout_buffer.values[pos] = values_np.ravel()
            rollout_buffer.log_probs[pos] = log_probs_np
            rollout_buffer.pos += 1
            rollout_buffer.full = rollout_buffer.pos == rollout_buffer.buffer_size
            algo._last_obs = new_obs
            algo._last_episode_starts = dones
        values = th.from_numpy(net.values(new_obs))
        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True


class FastTRPO(_LeanRollouts, TRPO):
    """sb3-contrib's TRPO with subsampled Fisher-vector products (see the module docs).

    :param policy: as for ``TRPO``.
    :param env: as for ``TRPO``.
    :param fisher_subsample: the conjugate gradient's Fisher-vector products use every
        ``fisher_subsample``-th sample of the batch; 1 uses all (sb3-contrib's update).
    :param manual_critic_grad: compute the gradients of an MLP critic by hand (see the module
        docs); ``False``: autograd, as sb3-contrib.
    :param lean_rollouts: collect rollouts with the policy's forward pass in NumPy where the
        policy allows it (:class:`_LeanRollouts`); ``False``: SB3's ``collect_rollouts``.
    :param kwargs: every other argument of ``sb3_contrib.TRPO``.
    """

    def __init__(
        self,
        policy: Any,
        env: VecEnv | str,
        fisher_subsample: int = 5,
        manual_critic_grad: bool = True,
        lean_rollouts: bool = True,
        **kwargs: Any,
    ) -> None:
        if isinstance(fisher_subsample, bool) or not isinstance(fisher_subsample, int) or fisher_subsample < 1:
            raise ValueError(f"fisher_subsample must be an int >= 1, got {fisher_subsample!r}")
        self.fisher_subsample = fisher_subsample
        self.manual_critic_grad = bool(manual_critic_grad)
        self.lean_rollouts = bool(lean_rollouts)
        self._actor_params: list[nn.Parameter] = []
        super().__init__(policy, env, **kwargs)

    def train(self) -> None:
        """sb3-contrib's update: the policy step (its own), then the critic's minibatch steps
        (:meth:`_critic_updates`)."""
        if isinstance(self.rollout_buffer.observations, dict):
            super().train()  # Dict observations: sb3-contrib's loop over its Dict buffer
            return
        n_critic_updates, self.n_critic_updates = self.n_critic_updates, 0
        try:
            with warnings.catch_warnings():  # np.mean of its (now empty) list of value losses
                warnings.filterwarnings("ignore", "Mean of empty slice", RuntimeWarning)
                warnings.filterwarnings("ignore", "invalid value encountered", RuntimeWarning)
                super().train()
        finally:
            self.n_critic_updates = n_critic_updates
        self._critic_updates()

    def _critic_updates(self) -> None:
        """``n_critic_updates`` epochs of minibatch regression of the returns, the minibatches
        drawn as ``RolloutBuffer.get`` draws them (one ``np.random.permutation`` per epoch)."""
        buffer = self.rollout_buffer
        n = buffer.buffer_size * buffer.n_envs
        batch_size = n if self.batch_size is None else self.batch_size
        obs = buffer.to_torch(buffer.observations)  # flattened by the policy step
        returns = buffer.to_torch(buffer.returns).flatten()
        optimizer = self.policy.optimizer
        critic = _MLPCritic.of(self.policy) if self.manual_critic_grad else None
        losses: list[th.Tensor] = []
        if critic is not None:
            optimizer.zero_grad()  # the actor's parameters keep no gradient: the step skips them
            critic.allocate_grads()
            with th.no_grad():
                self._manual_critic_steps(critic, obs, returns, n, batch_size, losses)
        else:
            for _ in range(self.n_critic_updates):
                indices = th.as_tensor(np.random.permutation(n))  # noqa: NPY002  (RolloutBuffer.get's generator)
                for start in range(0, n, batch_size):
                    batch = indices[start : start + batch_size]
                    value_loss = F.mse_loss(returns[batch], self.policy.predict_values(obs[batch]).flatten())
                    losses.append(value_loss.detach())
                    optimizer.zero_grad()
                    value_loss.backward()
                    for param in self._actor_params:  # as sb3-contrib: the KL constraint owns them
                        param.grad = None
                    optimizer.step()
        if losses:
            self.logger.record("train/value_loss", float(np.mean(th.stack(losses).double().numpy())))

    def _manual_critic_steps(
        self, critic: _MLPCritic, obs: th.Tensor, returns: th.Tensor, n: int, batch_size: int, losses: list[th.Tensor]
    ) -> None:
        """The critic's steps with the hand-written gradient (gradient recording off): the same
        permutations and minibatches as the autograd loop, each loss appended to ``losses``."""
        optimizer = self.policy.optimizer
        direct: _DirectFusedAdam | None = None
        for _ in range(self.n_critic_updates):
            indices = th.as_tensor(np.random.permutation(n))  # noqa: NPY002  (RolloutBuffer.get's generator)
            for start in range(0, n, batch_size):
                batch = indices[start : start + batch_size]
                # index_select: the rows obs[batch] takes, without Tensor.__getitem__'s parsing.
                losses.append(critic.mse_grad_(obs.index_select(0, batch), returns.index_select(0, batch)))
                if direct is not None:
                    direct.step()
                else:  # the first step creates Adam's state; later ones may skip torch.optim's dispatch
                    optimizer.step()
                    direct = _DirectFusedAdam.of(optimizer, critic.parameters)

    def _subsampled_kl(self) -> th.Tensor:
        """The mean KL between the current policy and a frozen copy of it on every
        ``fisher_subsample``-th sample of the rollout: zero, with the Fisher matrix of that
        subsample as its Hessian. ``train`` has already flattened the buffer."""
        buffer = self.rollout_buffer
        if not buffer.generator_ready:
            raise RuntimeError("FastTRPO: the rollout buffer must be flattened before the policy step")
        obs = buffer.to_torch(buffer.observations[:: self.fisher_subsample])
        with th.no_grad():
            # get_distribution returns the policy's one distribution object, updated in place:
            # the shallow copy keeps the old parameters' tensors, as sb3-contrib does.
            old = copy.copy(self.policy.get_distribution(obs))
        return kl_divergence(self.policy.get_distribution(obs), old).mean()

    def _compute_actor_grad(
        self, kl_div: th.Tensor, policy_objective: th.Tensor
    ) -> tuple[list[nn.Parameter], th.Tensor, th.Tensor, list[tuple[int, ...]]]:
        if self.fisher_subsample > 1:
            kl_div = self._subsampled_kl()
        # As sb3-contrib: the actor's parameters are those not named "value" whose KL gradient exists.
        candidates = [p for name, p in self.policy.named_parameters() if "value" not in name]
        kl_grads = th.autograd.grad(kl_div, candidates, create_graph=True, retain_graph=True, allow_unused=True)
        actor_params = [p for p, g in zip(candidates, kl_grads) if g is not None]
        self._actor_params = actor_params
        grad_kl = [g for g in kl_grads if g is not None]
        objective_grads = th.autograd.grad(policy_objective, actor_params, retain_graph=True)
        grad_shape = [tuple(g.shape) for g in grad_kl]
        return (
            actor_params,
            th.cat([g.reshape(-1) for g in objective_grads]),
            th.cat([g.reshape(-1) for g in grad_kl]),
            grad_shape,
        )


def _mlp_layers(net: nn.Module) -> list[tuple[nn.Linear, Any]] | None:
    """``net`` (an ``nn.Sequential`` of Linear layers, each followed by Tanh or ReLU) as
    ``(linear, activation function)`` pairs; ``None`` for any other network."""
    if not isinstance(net, nn.Sequential) or len(net) % 2:
        return None
    layers = list(net)
    pairs = list(zip(layers[::2], layers[1::2]))
    functions = {nn.Tanh: th.tanh, nn.ReLU: th.relu}
    if not all(type(lin) is nn.Linear and type(act) in functions for lin, act in pairs):
        return None
    return [(lin, functions[type(act)]) for lin, act in pairs]  # type: ignore[misc]


class _MLPCritic:
    """The value function of an SB3 ``MlpPolicy`` as its layers, with the gradient of the
    mean squared error written out (forward and backward of Linear + Tanh/ReLU layers)."""

    def __init__(self, hidden: list[tuple[nn.Linear, Any]], head: nn.Linear) -> None:
        self.hidden = hidden  # (linear, th.tanh or th.relu), as _mlp_layers gives them
        self.head = head

    @classmethod
    def of(cls, policy: nn.Module) -> _MLPCritic | None:
        """The critic of ``policy`` if it is such an MLP over flattened Box observations, else ``None``."""
        from gymnasium import spaces
        from stable_baselines3.common.torch_layers import FlattenExtractor

        extractor = getattr(policy, "vf_features_extractor", None)
        net = getattr(getattr(policy, "mlp_extractor", None), "value_net", None)
        head = getattr(policy, "value_net", None)
        if not (
            isinstance(getattr(policy, "observation_space", None), spaces.Box)
            and type(extractor) is FlattenExtractor
            and isinstance(net, nn.Module)
            and isinstance(head, nn.Linear)
            and head.out_features == 1
        ):
            return None
        hidden = _mlp_layers(net)
        if hidden is None or any(lin.bias is None for lin in [*(lin for lin, _ in hidden), head]):
            return None
        return cls(hidden, head)

    @property
    def parameters(self) -> list[th.Tensor]:
        """The critic's parameters, each layer's weight then bias, the head last."""
        return [p for linear in [*(lin for lin, _ in self.hidden), self.head] for p in (linear.weight, linear.bias)]

    def allocate_grads(self) -> None:
        """Give every critic parameter a ``.grad`` tensor that :meth:`set_mse_grad` fills in place."""
        for param in self.parameters:
            if param.grad is None:
                param.grad = th.zeros_like(param)

    def set_mse_grad(self, obs: th.Tensor, returns: th.Tensor) -> th.Tensor:
        """Set the ``.grad`` of every critic parameter to the gradient of
        ``mse(returns, V(obs))`` (in place where :meth:`allocate_grads` gave it one); returns
        that loss."""
        with th.no_grad():
            return self.mse_grad_(obs, returns)

    def mse_grad_(self, obs: th.Tensor, returns: th.Tensor) -> th.Tensor:
        """:meth:`set_mse_grad` for a caller that has turned gradient recording off."""
        inputs, out = _mlp_forward(self.hidden, self.head, obs.flatten(1).float())
        error = out.squeeze(1) - returns
        loss = error.square().mean()
        _mlp_backward(self.hidden, self.head, inputs, (error * (2.0 / returns.shape[0])).unsqueeze(1))
        return loss


class _SDEActorGrad:
    """The actor's half of :class:`_GaussianMLPGrad` for gSDE (SB3's
    ``StateDependentNoiseDistribution`` with ``exp`` std, features not learnt, no squashing):
    the log-probability of actions under the Gaussian of mean ``action_net(latent)`` and
    variance ``latent**2 @ std**2 + epsilon`` (``latent`` the actor's last hidden layer, held
    fixed there as SB3 detaches it), and its gradient written back through the mean into the
    actor's layers and head, and through the variance into ``log_std``."""

    def __init__(self, policy: LeanMlpPolicy, dist: StateDependentNoiseDistribution) -> None:
        assert policy._numpy_layers is not None
        self.pi = policy._numpy_layers[0]
        self.action_net = policy._lean_heads[0]
        self.log_std: nn.Parameter = policy.log_std
        self.epsilon = float(dist.epsilon)

    @classmethod
    def of(cls, policy: nn.Module) -> _SDEActorGrad | None:
        """For a :class:`LeanMlpPolicy` with gSDE on its lean layers (see the class docs) whose
        actor layers and head have biases; ``None`` otherwise."""
        if not isinstance(policy, LeanMlpPolicy) or policy._numpy_layers is None:
            return None
        dist = policy.action_dist
        if not isinstance(dist, StateDependentNoiseDistribution) or dist.use_expln or dist.learn_features:
            return None
        log_std = getattr(policy, "log_std", None)
        linears = [*(lin for lin, _ in policy._numpy_layers[0]), policy._lean_heads[0]]
        if not isinstance(log_std, nn.Parameter) or log_std.dim() != 2 or any(lin.bias is None for lin in linears):
            return None
        return cls(policy, dist)

    def evaluate_actor(self, features: th.Tensor, actions: th.Tensor) -> tuple[th.Tensor, tuple[Any, ...]]:
        """The log-probabilities of ``actions`` given the flattened observations ``features``
        (``get_distribution(obs).log_prob(actions)``'s to float rounding), and what
        :meth:`set_actor_grad` needs."""
        pi_inputs, mean = _mlp_forward(self.pi, self.action_net, features)
        var_std = th.exp(self.log_std) ** 2  # (latent, 1) without full_std: broadcast over the actions
        latent_sq = pi_inputs[-1] ** 2
        scale = th.sqrt(latent_sq @ var_std.expand(latent_sq.shape[1], mean.shape[1]) + self.epsilon)
        log_prob = (-((actions - mean) ** 2) / (2 * scale**2) - scale.log() - _LOG_SQRT_2PI).sum(dim=1)
        return log_prob, (pi_inputs, actions, mean, scale, latent_sq, var_std)

    def set_actor_grad(self, actor: tuple[Any, ...], g_log_prob: th.Tensor, with_log_std: bool = True) -> None:
        """Set the ``.grad`` of the actor's layers and head (and of ``log_std`` with
        ``with_log_std``) for a loss whose gradient in the log-probabilities is ``g_log_prob``."""
        pi_inputs, actions, mean, scale, latent_sq, var_std = actor
        z = (actions - mean) / scale
        g = g_log_prob.unsqueeze(1)
        _mlp_backward(self.pi, self.action_net, pi_inputs, g * z / scale)
        if with_log_std:
            # d log_prob / d var = (z**2 - 1) / (2 var); d var / d log_std = 2 latent**2 std**2
            g_var = latent_sq.t() @ (g * (z * z - 1.0) / (scale * scale))
            if var_std.shape[1] == 1:  # one std per latent entry: summed over the actions
                g_var = g_var.sum(dim=1, keepdim=True)
            _set_grad(self.log_std, th.mul, g_var, var_std)


def _mlp_forward(
    hidden: list[tuple[nn.Linear, Any]], head: nn.Linear, x: th.Tensor
) -> tuple[list[th.Tensor], th.Tensor]:
    """The input of every layer (``x``, then each hidden layer's output) and the head's output
    of an MLP given as :func:`_mlp_layers` pairs and a Linear head; the same operations as the
    modules' calls (``F.linear`` of a 2-D input with a bias is this ``addmm``)."""
    inputs = [x]
    for linear, act in hidden:
        inputs.append(act(th.addmm(linear.bias, inputs[-1], linear.weight.t())))
    return inputs, th.addmm(head.bias, inputs[-1], head.weight.t())


def _mlp_backward(
    hidden: list[tuple[nn.Linear, Any]], head: nn.Linear, inputs: list[th.Tensor], d_out: th.Tensor
) -> None:
    """Set the ``.grad`` of the MLP's parameters (see :func:`_mlp_forward`) for the gradient
    ``d_out`` of the head's output: the backward pass of Linear + Tanh/ReLU layers."""
    _set_grad(head.weight, th.mm, d_out.t(), inputs[-1])
    _set_grad(head.bias, th.sum, d_out, 0)
    d_in = d_out @ head.weight
    for k in range(len(hidden) - 1, -1, -1):
        linear, act = hidden[k]
        out = inputs[k + 1]
        # th.rsub(x, 1.0) is 1.0 - x without Tensor.__rsub__'s Python wrapper.
        d_pre = d_in * th.rsub(out * out, 1.0) if act is th.tanh else d_in * (out > 0)
        _set_grad(linear.weight, th.mm, d_pre.t(), inputs[k])
        _set_grad(linear.bias, th.sum, d_pre, 0)
        if k:
            d_in = d_pre @ linear.weight


def _set_grad(param: th.Tensor, op: Any, *args: Any) -> None:
    """``param.grad = op(*args)``, written into the existing ``.grad`` when there is one."""
    if param.grad is None:
        param.grad = op(*args)
    else:
        op(*args, out=param.grad)


class _DirectFusedAdam:
    """``optimizer.step()`` of a fused ``torch.optim.Adam`` for a fixed list of parameters whose
    state exists and whose ``.grad`` tensors stay the same objects: the same two operations
    ``torch.optim`` ends in (``torch._foreach_add_`` on the step counts, ``torch._fused_adam_``),
    without its per-call dispatch (about a third of a critic step on CPU). The same update bit
    for bit (tested). :meth:`of` returns ``None`` for anything else: another optimizer or torch
    without the op, options other than plain Adam, parameters without state, step hooks."""

    def __init__(self, optimizer: th.optim.Optimizer, params: Sequence[th.Tensor]) -> None:
        self.group = optimizer.param_groups[0]
        self.params = list(params)
        self.grads: list[th.Tensor] = [p.grad for p in params if p.grad is not None]
        state = optimizer.state
        self.exp_avgs = [state[p]["exp_avg"] for p in params]
        self.exp_avg_sqs = [state[p]["exp_avg_sq"] for p in params]
        self.steps = [state[p]["step"] for p in params]

    @classmethod
    def of(cls, optimizer: th.optim.Optimizer, params: Sequence[th.Tensor]) -> _DirectFusedAdam | None:
        from torch.optim import optimizer as optim_module

        if getattr(th, "_fused_adam_", None) is None or type(optimizer) is not th.optim.Adam:
            return None
        if len(optimizer.param_groups) != 1:
            return None
        group = optimizer.param_groups[0]
        plain = (
            group.get("fused")
            and not group.get("amsgrad")
            and not group.get("maximize")
            and not group.get("capturable")
            and not group.get("differentiable")
            and not group.get("decoupled_weight_decay")
            and group.get("weight_decay") == 0
            and isinstance(group.get("lr"), float)
        )
        hooks = (
            optimizer._optimizer_step_pre_hooks,
            optimizer._optimizer_step_post_hooks,
            optim_module._global_optimizer_pre_hooks,
            optim_module._global_optimizer_post_hooks,
        )
        in_group = {id(p) for p in group["params"]}
        ready = all(
            id(p) in in_group and p.grad is not None and {"exp_avg", "exp_avg_sq", "step"} <= set(optimizer.state[p])
            for p in params
        )
        if not plain or any(hooks) or not ready:
            return None
        return cls(optimizer, params)

    def step(self) -> None:
        group = self.group
        beta1, beta2 = group["betas"]
        th._foreach_add_(self.steps, 1)
        th._fused_adam_(
            self.params,
            self.grads,
            self.exp_avgs,
            self.exp_avg_sqs,
            [],
            self.steps,
            amsgrad=False,
            lr=group["lr"],
            beta1=beta1,
            beta2=beta2,
            weight_decay=0.0,
            eps=group["eps"],
            maximize=False,
            grad_scale=None,
            found_inf=None,
        )


_LOG_SQRT_2PI = math.log(math.sqrt(2 * math.pi))


class LeanMlpPolicy(ActorCriticPolicy):
    """SB3's ``MlpPolicy`` with a leaner ``forward`` and ``evaluate_actions`` (module docs).

    It takes every argument of ``ActorCriticPolicy``. The lean path is used for what
    ``MlpPolicy`` builds by default: Box observations through a flatten extractor shared by
    actor and critic, Linear + Tanh/ReLU layers, a diagonal Gaussian without gSDE. Any other
    configuration runs ``ActorCriticPolicy``'s own code. With gSDE (without squashing) the
    rollouts of :class:`FastTRPO` and :class:`FastPPO` still take the NumPy forward pass
    (:class:`_LeanRollouts`).
    """

    def _build(self, lr_schedule: Any) -> None:
        super()._build(lr_schedule)
        self.distribution_changed()

    def distribution_changed(self) -> None:
        """Choose the lean paths for the policy's layers and distribution as they are now: called
        after building, and by whatever replaces the distribution later
        (:func:`~sb3_latent_bonus.callbacks.sde_to_gaussian`)."""
        from gymnasium import spaces
        from stable_baselines3.common.torch_layers import FlattenExtractor

        pi = _mlp_layers(self.mlp_extractor.policy_net)
        vf = _mlp_layers(self.mlp_extractor.value_net)
        mlp = (
            isinstance(self.observation_space, spaces.Box)
            and self.share_features_extractor
            and type(self.features_extractor) is FlattenExtractor
            and isinstance(self.action_net, nn.Linear)
            and isinstance(self.value_net, nn.Linear)
        )
        gaussian = type(self.action_dist) is DiagGaussianDistribution and not self.use_sde
        sde = type(self.action_dist) is StateDependentNoiseDistribution and self.action_dist.bijector is None
        layers = (pi, vf) if mlp and pi is not None and vf is not None else None
        # forward's and evaluate_actions' lean path: the diagonal Gaussian
        self._lean_layers: tuple[list[tuple[nn.Linear, Any]], list[tuple[nn.Linear, Any]]] | None = (
            layers if gaussian else None
        )
        # the NumPy rollouts' (_NumpyActorCritic): the diagonal Gaussian and gSDE without squashing
        self._numpy_layers = layers if gaussian or sde else None
        self._lean_heads: tuple[nn.Linear, nn.Linear] = (self.action_net, self.value_net)  # type: ignore[assignment]
        # for imitation_grad_'s every step (of() costs about 90 us; the parameters are fixed now)
        self._imitation_grad: _GaussianMLPGrad | _SDEActorGrad | None = _GaussianMLPGrad.of(self) or _SDEActorGrad.of(
            self
        )

    def _lean_latents(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """The actor's and critic's latents, as ``mlp_extractor(extract_features(obs))``."""
        pi_layers, vf_layers = self._lean_layers or ([], [])
        features = obs.float().flatten(1)
        latent_pi = latent_vf = features
        for linear, act in pi_layers:
            latent_pi = act(F.linear(latent_pi, linear.weight, linear.bias))
        for linear, act in vf_layers:
            latent_vf = act(F.linear(latent_vf, linear.weight, linear.bias))
        return latent_pi, latent_vf

    def forward(self, obs: th.Tensor, deterministic: bool = False) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        if self._lean_layers is None:
            return super().forward(obs, deterministic)
        latent_pi, latent_vf = self._lean_latents(obs)
        action_net, value_net = self._lean_heads
        values = F.linear(latent_vf, value_net.weight, value_net.bias)
        mean = F.linear(latent_pi, action_net.weight, action_net.bias)
        std = th.ones_like(mean) * self.log_std.exp()
        if deterministic:
            actions = mean
        else:  # Normal.rsample's draw
            actions = mean + th.empty(mean.shape, dtype=mean.dtype, device=mean.device).normal_() * std
        log_prob = (-((actions - mean) ** 2) / (2 * std**2) - std.log() - _LOG_SQRT_2PI).sum(dim=1)
        return actions.reshape((-1, *self.action_space.shape)), values, log_prob  # type: ignore[misc]

    def evaluate_actions(self, obs: Any, actions: th.Tensor) -> tuple[th.Tensor, th.Tensor, th.Tensor | None]:
        if self._lean_layers is None:
            return super().evaluate_actions(obs, actions)
        latent_pi, latent_vf = self._lean_latents(obs)
        action_net, value_net = self._lean_heads
        mean = F.linear(latent_pi, action_net.weight, action_net.bias)
        std = th.ones_like(mean) * self.log_std.exp()
        log_prob = (-((actions - mean) ** 2) / (2 * std**2) - std.log() - _LOG_SQRT_2PI).sum(dim=1)
        values = F.linear(latent_vf, value_net.weight, value_net.bias)
        entropy = (0.5 + 0.5 * math.log(2 * math.pi) + th.log(std)).sum(dim=1)
        return values, log_prob, entropy

    def imitation_grad_(
        self, obs: th.Tensor, actions: th.Tensor, max_nlogp: float, train_log_std: bool
    ) -> th.Tensor | None:
        """One self-imitation step's gradient written out by hand, the hook
        :class:`~sb3_latent_bonus.callbacks.SelfImitationCallback` calls instead of autograd.

        Sets the ``.grad`` of the actor's layers and head (and of ``log_std`` with
        ``train_log_std``) for the loss ``mean(clamp(-log_prob(actions), max=max_nlogp))`` and
        returns that loss; the critic's gradients are left as they are. The same loss as
        autograd's and its gradient to float rounding (tested), through the actor's half of
        the PPO gradient (:class:`_GaussianMLPGrad`; with gSDE :class:`_SDEActorGrad`).
        ``None`` where that does not apply (off the lean layers, a bias-free layer, gSDE with
        ``use_expln`` or ``learn_features``): the callback then uses autograd.
        """
        grad = self._imitation_grad
        if grad is None:
            return None
        with th.no_grad():
            log_prob, actor = grad.evaluate_actor(obs.float().flatten(1), actions)
            nlogp = th.neg(log_prob)
            loss = th.clamp(nlogp, max=max_nlogp).mean()
            # d loss / d log_prob: -1/n where the clip lets the gradient through (clamp's own rule)
            grad.set_actor_grad(actor, (nlogp <= max_nlogp).to(nlogp.dtype) * (-1.0 / nlogp.shape[0]), train_log_std)
        return loss


class FastPPO(_LeanRollouts, PPO):
    """SB3's ``PPO`` with a leaner update (module docs): the same epochs, minibatches, losses,
    logs and early stop, with

    1. the minibatches indexed from the flattened rollout directly, with the permutation
       ``RolloutBuffer.get`` draws (one ``np.random.permutation`` per epoch);
    2. for :class:`LeanMlpPolicy`'s lean path (``manual_grad=True``, the default), the
       gradient of PPO's loss written out by hand (the clipped surrogate, the Gaussian
       log-likelihood, the entropy and the value loss, back through both MLPs) instead of
       autograd building a graph per minibatch: autograd's gradient to float rounding
       (tested);
    3. the gradient clipping and, with a plain fused Adam (the presets'), the optimizer step
       as the operations ``clip_grad_norm_`` and ``optimizer.step()`` run, without their
       per-call dispatch (bit for bit, tested).

    With ``manual_grad=False`` the update is SB3's bit for bit (tested). Dict observations,
    gSDE and policies other than :class:`LeanMlpPolicy`'s lean path take autograd; Dict
    observations take SB3's own ``train``.

    :param manual_grad: write the gradient by hand where the policy allows it.
    :param lean_rollouts: collect rollouts with the policy's forward pass in NumPy where the
        policy allows it (:class:`_LeanRollouts`); ``False``: SB3's ``collect_rollouts``.
    :param kwargs: every other argument of ``stable_baselines3.PPO``.
    """

    def __init__(
        self, policy: Any, env: VecEnv | str, manual_grad: bool = True, lean_rollouts: bool = True, **kwargs: Any
    ) -> None:
        self.manual_grad = bool(manual_grad)
        self.lean_rollouts = bool(lean_rollouts)
        super().__init__(policy, env, **kwargs)

    def train(self) -> None:
        """One PPO update over the current rollout (SB3's ``PPO.train``, leaner)."""
        from gymnasium import spaces

        buffer = self.rollout_buffer
        if isinstance(buffer.observations, dict):
            super().train()
            return
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        clip_range = float(self.clip_range(self._current_progress_remaining))  # type: ignore[operator]
        clip_range_vf = None
        if self.clip_range_vf is not None:
            clip_range_vf = float(self.clip_range_vf(self._current_progress_remaining))  # type: ignore[operator]
        grad = _GaussianMLPGrad.of(self.policy) if self.manual_grad else None
        params = list(self.policy.parameters())
        if grad is not None:
            grad.allocate_grads()
        if not buffer.generator_ready:  # as RolloutBuffer.get: flatten once
            for name in ("observations", "actions", "values", "log_probs", "advantages", "returns"):
                buffer.__dict__[name] = buffer.swap_and_flatten(buffer.__dict__[name])
            buffer.generator_ready = True
        n = buffer.buffer_size * buffer.n_envs
        batch_size = n if self.batch_size is None else self.batch_size
        to_torch = buffer.to_torch
        all_obs = to_torch(buffer.observations)
        all_actions = to_torch(buffer.actions.astype(np.float32, copy=False))
        all_old_values = to_torch(buffer.values.flatten())
        all_old_log_prob = to_torch(buffer.log_probs.flatten())
        all_advantages = to_torch(buffer.advantages.flatten())
        all_returns = to_torch(buffer.returns.flatten())
        discrete = isinstance(self.action_space, spaces.Discrete)
        optimizer = self.policy.optimizer
        direct: _DirectFusedAdam | None = None

        entropy_losses: list[th.Tensor] = []
        pg_losses: list[th.Tensor] = []
        value_losses: list[th.Tensor] = []
        clip_fractions: list[th.Tensor] = []
        approx_kl_divs: list[np.ndarray] = []
        loss = th.zeros(())
        continue_training = True
        for epoch in range(self.n_epochs):
            approx_kl_divs = []
            indices = th.as_tensor(np.random.permutation(n))  # noqa: NPY002  (RolloutBuffer.get's generator)
            for start in range(0, n, batch_size):
                batch = indices[start : start + batch_size]
                actions = all_actions[batch]
                if discrete:
                    actions = actions.long().flatten()
                old_log_prob, returns = all_old_log_prob[batch], all_returns[batch]
                cache = None
                entropy_or_none: th.Tensor | None
                if grad is not None:
                    with th.no_grad():
                        values, log_prob, entropy_or_none, cache = grad.evaluate(all_obs[batch], actions)
                else:
                    values, log_prob, entropy_or_none = self.policy.evaluate_actions(all_obs[batch], actions)
                values = values.flatten()
                advantages = all_advantages[batch]
                if self.normalize_advantage and len(advantages) > 1:
                    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
                with th.set_grad_enabled(grad is None):
                    ratio = th.exp(log_prob - old_log_prob)
                    policy_loss_1 = advantages * ratio
                    policy_loss_2 = advantages * th.clamp(ratio, 1 - clip_range, 1 + clip_range)
                    policy_loss = -th.min(policy_loss_1, policy_loss_2).mean()
                    pg_losses.append(policy_loss.detach())
                    clip_fractions.append(th.mean((th.abs(ratio.detach() - 1) > clip_range).float()))
                    value_diff = None
                    if clip_range_vf is None:
                        values_pred = values
                    else:
                        old_values = all_old_values[batch]
                        value_diff = values - old_values
                        values_pred = old_values + th.clamp(value_diff, -clip_range_vf, clip_range_vf)
                    value_loss = F.mse_loss(returns, values_pred)
                    value_losses.append(value_loss.detach())
                    entropy_loss = -th.mean(-log_prob) if entropy_or_none is None else -th.mean(entropy_or_none)
                    entropy_losses.append(entropy_loss.detach())
                    loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss
                with th.no_grad():
                    log_ratio = log_prob - old_log_prob
                    approx_kl_div = th.mean((th.exp(log_ratio) - 1) - log_ratio).cpu().numpy()
                    approx_kl_divs.append(approx_kl_div)
                if self.target_kl is not None and approx_kl_div > 1.5 * self.target_kl:
                    continue_training = False
                    if self.verbose >= 1:
                        print(f"Early stopping at step {epoch} due to reaching max kl: {approx_kl_div:.2f}")
                    break
                if grad is not None and cache is not None:
                    with th.no_grad():
                        g_values = self.vf_coef * 2.0 / len(returns) * (values_pred - returns)
                        if clip_range_vf is not None and value_diff is not None:  # clamp: gradient on [-c, c]
                            g_values = g_values * ((value_diff >= -clip_range_vf) & (value_diff <= clip_range_vf))
                        g_log_prob = _clipped_surrogate_grad(
                            policy_loss_1, policy_loss_2, ratio, advantages, 1 - clip_range, 1 + clip_range
                        )
                        grad.set_grad(cache, g_log_prob, g_values, -float(self.ent_coef))
                else:
                    optimizer.zero_grad()
                    loss.backward()
                _clip_grad_norm(params, self.max_grad_norm)
                if direct is not None:
                    direct.step()
                else:
                    optimizer.step()
                    if grad is not None:  # the gradients stay the same tensors: later steps may go direct
                        direct = _DirectFusedAdam.of(optimizer, params)
            self._n_updates += 1
            if not continue_training:
                break

        explained_var = explained_variance(buffer.values.flatten(), buffer.returns.flatten())
        self.logger.record("train/entropy_loss", np.mean(_floats(entropy_losses)))
        self.logger.record("train/policy_gradient_loss", np.mean(_floats(pg_losses)))
        self.logger.record("train/value_loss", np.mean(_floats(value_losses)))
        self.logger.record("train/approx_kl", np.mean(approx_kl_divs))
        self.logger.record("train/clip_fraction", np.mean(_floats(clip_fractions)))
        self.logger.record("train/loss", loss.item())
        self.logger.record("train/explained_variance", explained_var)
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", th.exp(self.policy.log_std).mean().item())
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)
        if clip_range_vf is not None:
            self.logger.record("train/clip_range_vf", clip_range_vf)


def _floats(values: list[th.Tensor]) -> list[float]:
    """The scalars' ``.item()`` values, read in one go."""
    return th.stack(values).tolist() if values else []


def _clipped_surrogate_grad(
    loss_1: th.Tensor, loss_2: th.Tensor, ratio: th.Tensor, advantages: th.Tensor, low: float, high: float
) -> th.Tensor:
    """The gradient of ``-min(loss_1, loss_2).mean()`` (PPO's clipped surrogate, ``loss_1 =
    A * ratio``, ``loss_2 = A * clamp(ratio, low, high)``) with respect to the log-probabilities,
    as autograd takes it: ``torch.min`` splits a tie evenly, ``clamp`` passes the gradient on
    its closed interval."""
    tie = loss_1 == loss_2
    w_1 = th.where(tie, 0.5, (loss_1 < loss_2).to(ratio.dtype))
    w_2 = th.where(tie, 0.5, (loss_2 < loss_1).to(ratio.dtype)) * ((ratio >= low) & (ratio <= high))
    return (w_1 + w_2) * advantages * ratio * (-1.0 / len(ratio))


def _clip_grad_norm(params: list[nn.Parameter], max_norm: float) -> None:
    """``torch.nn.utils.clip_grad_norm_(params, max_norm)`` for CPU float tensors: the same
    operations (a foreach norm per gradient, the norm of those, a foreach scale), without its
    grouping by device and dtype per call; other gradients take torch's own."""
    grads = [p.grad for p in params if p.grad is not None]
    if not grads:
        return
    if any(g.device.type != "cpu" or g.dtype != grads[0].dtype or g.is_sparse for g in grads):
        th.nn.utils.clip_grad_norm_(params, max_norm)
        return
    with th.no_grad():
        total_norm = th.linalg.vector_norm(th.stack(th._foreach_norm(grads, 2.0)), 2.0)
        clip_coef = float(max_norm) / (total_norm + 1e-6)
        th._foreach_mul_(grads, th.clamp(clip_coef, max=1.0))


class _GaussianMLPGrad:
    """:class:`LeanMlpPolicy`'s ``evaluate_actions`` with the layers' outputs kept, and the
    gradient of a loss in its log-probabilities, values and ``log_std`` written back through
    the Gaussian head and both MLPs into every parameter's ``.grad``."""

    def __init__(self, policy: LeanMlpPolicy) -> None:
        assert policy._lean_layers is not None
        self.pi, self.vf = policy._lean_layers
        self.action_net, self.value_net = policy._lean_heads
        self.log_std: nn.Parameter = policy.log_std
        self.parameters = list(policy.parameters())

    @classmethod
    def of(cls, policy: nn.Module) -> _GaussianMLPGrad | None:
        """For a :class:`LeanMlpPolicy` on its lean path whose parameters are the two MLPs, the
        two heads and ``log_std``, with biases everywhere; ``None`` otherwise."""
        if not isinstance(policy, LeanMlpPolicy) or policy._lean_layers is None:
            return None
        pi, vf = policy._lean_layers
        linears = [*(lin for lin, _ in pi), *(lin for lin, _ in vf), *policy._lean_heads]
        log_std = getattr(policy, "log_std", None)
        if not isinstance(log_std, nn.Parameter) or log_std.dim() != 1 or any(lin.bias is None for lin in linears):
            return None
        ours = {id(log_std), *(id(p) for lin in linears for p in (lin.weight, lin.bias))}
        if ours != {id(p) for p in policy.parameters()}:
            return None
        return cls(policy)

    def allocate_grads(self) -> None:
        """Give every parameter a ``.grad`` tensor that :meth:`set_grad` fills in place."""
        for param in self.parameters:
            if param.grad is None:
                param.grad = th.zeros_like(param)

    def evaluate(self, obs: th.Tensor, actions: th.Tensor) -> tuple[th.Tensor, th.Tensor, th.Tensor, tuple[Any, ...]]:
        """``(values, log_prob, entropy)`` as ``evaluate_actions`` gives them (bit for bit), and
        what :meth:`set_grad` needs. Call it under ``torch.no_grad()``."""
        features = obs.float().flatten(1)
        log_prob, actor = self.evaluate_actor(features, actions)
        vf_inputs, values = _mlp_forward(self.vf, self.value_net, features)
        std = actor[-1]
        entropy = (0.5 + 0.5 * math.log(2 * math.pi) + th.log(std)).sum(dim=1)
        return values, log_prob, entropy, (actor, vf_inputs)

    def evaluate_actor(self, features: th.Tensor, actions: th.Tensor) -> tuple[th.Tensor, tuple[Any, ...]]:
        """The actor's half of :meth:`evaluate`: the log-probabilities of ``actions`` given the
        flattened observations ``features``, and what :meth:`set_actor_grad` needs."""
        pi_inputs, mean = _mlp_forward(self.pi, self.action_net, features)
        std = th.ones_like(mean) * self.log_std.exp()
        log_prob = (-((actions - mean) ** 2) / (2 * std**2) - std.log() - _LOG_SQRT_2PI).sum(dim=1)
        return log_prob, (pi_inputs, actions, mean, std)

    def set_actor_grad(self, actor: tuple[Any, ...], g_log_prob: th.Tensor, with_log_std: bool = True) -> None:
        """Set the ``.grad`` of the actor's layers and head (and of ``log_std`` with
        ``with_log_std``) for a loss whose gradient in the log-probabilities is ``g_log_prob``."""
        pi_inputs, actions, mean, std = actor
        z = (actions - mean) / std
        g = g_log_prob.unsqueeze(1)
        _mlp_backward(self.pi, self.action_net, pi_inputs, g * z / std)
        if with_log_std:
            _set_grad(self.log_std, th.sum, g * (z * z - 1.0), 0)

    def set_grad(self, cache: tuple[Any, ...], g_log_prob: th.Tensor, g_values: th.Tensor, g_entropy: float) -> None:
        """Set every parameter's ``.grad`` for a loss whose gradient is ``g_log_prob`` in the
        log-probabilities, ``g_values`` in the values (both per sample) and ``g_entropy`` in the
        minibatch's mean entropy."""
        actor, vf_inputs = cache
        self.set_actor_grad(actor, g_log_prob)
        if self.log_std.grad is not None:
            self.log_std.grad.add_(g_entropy)
        _mlp_backward(self.vf, self.value_net, vf_inputs, g_values.unsqueeze(1))
