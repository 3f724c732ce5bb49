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
   generator. They draw the same permutations from NumPy's global generator, so they take
   the same steps as sb3-contrib's loop (tested bit for bit).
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
    :param kwargs: every other argument of ``sb3_contrib.TRPO``.
    """

    def __init__(self, policy: Any, env: VecEnv | str, fisher_subsample: int = 5, **kwargs: Any) -> None:
        if isinstance(fisher_subsample, bool) or not isinstance(fisher_subsample, int) or fisher_subsample < 1:
            raise ValueError(f"fisher_subsample must be an int >= 1, got {fisher_subsample!r}")
        self.fisher_subsample = fisher_subsample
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
            with warnings.catch_warnings():  # its log of the (now empty) value losses
                warnings.filterwarnings("ignore", category=RuntimeWarning)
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
        losses = []
        for _ in range(self.n_critic_updates):
            indices = th.as_tensor(np.random.permutation(n))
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
