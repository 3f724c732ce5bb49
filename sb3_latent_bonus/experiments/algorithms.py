"""The algorithms the experiments train: SB3's PPO and a faster TRPO.

:class:`FastTRPO` is sb3-contrib's ``TRPO`` with two changes to its policy step, found by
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
"""

from __future__ import annotations

import copy
import warnings
from typing import Any

import numpy as np
import torch as th
from sb3_contrib import TRPO
from stable_baselines3.common.distributions import kl_divergence
from stable_baselines3.common.vec_env import VecEnv
from torch import nn
from torch.nn import functional as F


class FastTRPO(TRPO):
    """sb3-contrib's TRPO with subsampled Fisher-vector products (see the module docs).

    :param policy: as for ``TRPO``.
    :param env: as for ``TRPO``.
    :param fisher_subsample: the conjugate gradient's Fisher-vector products use every
        ``fisher_subsample``-th sample of the batch; 1 uses all (sb3-contrib's update).
    :param manual_critic_grad: compute the gradients of an MLP critic by hand (see the module
        docs); ``False``: autograd, as sb3-contrib.
    :param kwargs: every other argument of ``sb3_contrib.TRPO``.
    """

    def __init__(
        self,
        policy: Any,
        env: VecEnv | str,
        fisher_subsample: int = 5,
        manual_critic_grad: bool = True,
        **kwargs: Any,
    ) -> None:
        if isinstance(fisher_subsample, bool) or not isinstance(fisher_subsample, int) or fisher_subsample < 1:
            raise ValueError(f"fisher_subsample must be an int >= 1, got {fisher_subsample!r}")
        self.fisher_subsample = fisher_subsample
        self.manual_critic_grad = bool(manual_critic_grad)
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
        if critic is not None:
            optimizer.zero_grad()  # the actor's parameters keep no gradient: the step skips them
        losses = []
        for _ in range(self.n_critic_updates):
            indices = th.as_tensor(np.random.permutation(n))  # noqa: NPY002  (RolloutBuffer.get's generator)
            for start in range(0, n, batch_size):
                batch = indices[start : start + batch_size]
                if critic is not None:
                    losses.append(critic.set_mse_grad(obs[batch], returns[batch]))
                    optimizer.step()
                    continue
                value_loss = F.mse_loss(returns[batch], self.policy.predict_values(obs[batch]).flatten())
                losses.append(value_loss.detach())
                optimizer.zero_grad()
                value_loss.backward()
                for param in self._actor_params:  # as sb3-contrib: the KL constraint owns them
                    param.grad = None
                optimizer.step()
        if losses:
            self.logger.record("train/value_loss", float(np.mean(th.stack(losses).double().numpy())))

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


class _MLPCritic:
    """The value function of an SB3 ``MlpPolicy`` as its layers, with the gradient of the
    mean squared error written out (forward and backward of Linear + Tanh/ReLU layers)."""

    _ACTIVATIONS = (nn.Tanh, nn.ReLU)

    def __init__(self, hidden: list[tuple[nn.Linear, nn.Module]], head: nn.Linear) -> None:
        self.hidden = hidden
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
            and isinstance(net, nn.Sequential)
            and isinstance(head, nn.Linear)
            and head.out_features == 1
        ):
            return None
        layers = list(net)
        if len(layers) % 2:
            return None
        hidden = list(zip(layers[::2], layers[1::2]))
        linears = [lin for lin, _ in hidden] + [head]
        if not all(type(lin) is nn.Linear and type(act) in cls._ACTIVATIONS for lin, act in hidden) or any(
            lin.bias is None for lin in linears
        ):
            return None
        return cls(hidden, head)  # type: ignore[arg-type]

    def set_mse_grad(self, obs: th.Tensor, returns: th.Tensor) -> th.Tensor:
        """Set the ``.grad`` of every critic parameter to the gradient of
        ``mse(returns, V(obs))``; returns that loss."""
        with th.no_grad():
            inputs = [obs.flatten(1).float()]
            for linear, act in self.hidden:
                pre = th.addmm(linear.bias, inputs[-1], linear.weight.t())
                inputs.append(th.tanh(pre) if isinstance(act, nn.Tanh) else th.relu(pre))
            values = th.addmm(self.head.bias, inputs[-1], self.head.weight.t()).squeeze(1)
            error = values - returns
            loss = error.square().mean()
            d_out = (error * (2.0 / len(returns))).unsqueeze(1)
            self.head.weight.grad = d_out.t() @ inputs[-1]
            self.head.bias.grad = d_out.sum(0)
            d_in = d_out @ self.head.weight
            for k in range(len(self.hidden) - 1, -1, -1):
                linear, act = self.hidden[k]
                out = inputs[k + 1]
                d_pre = d_in * (1.0 - out * out) if isinstance(act, nn.Tanh) else d_in * (out > 0)
                linear.weight.grad = d_pre.t() @ inputs[k]
                linear.bias.grad = d_pre.sum(0)
                if k:
                    d_in = d_pre @ linear.weight
        return loss
