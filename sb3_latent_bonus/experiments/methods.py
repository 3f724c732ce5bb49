"""The one table of methods: name -> what the method does to the env, the callbacks and the
algorithm's arguments.

The paper's five methods share one code path; the state bonuses differ only in the feature map
phi(s). The bonuses users pick instead, RND and RE3, are two more rows that change the novelty
model over phi(s) (:mod:`sb3_latent_bonus.novelty`). ``run.py``, ``exploration.py``, the
benchmark and the CLI only look names up here, so a new method is one new row.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv

from sb3_latent_bonus.callbacks import ActionEntropyBonusCallback, VAERetrainCallback
from sb3_latent_bonus.envs.tasks import PusherLayout
from sb3_latent_bonus.wrappers import EncoderSpec, VecLatentEntropyBonus

#: phi(s) of a state-bonus method, from the run's encoder path and the env's layout.
FeatureChoice = Callable[[str | None, PusherLayout], EncoderSpec]


@dataclass
class Setup:
    """What a method made of a run: the env to train on, extra callbacks, algorithm arguments."""

    venv: VecEnv
    callbacks: list[BaseCallback] = field(default_factory=list)
    algo_kwargs: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Method:
    """One row of :data:`METHODS`.

    :param name: the name used by the CLI, configs and run ids.
    :param summary: one line for help texts and tables.
    :param feature: phi for a state bonus (a novelty model over phi(s), refit every rollout), or
        ``None``.
    :param density: the novelty model over phi(s): ``"vae"`` (the paper's), ``"rnd"`` or ``"re3"``
        (:mod:`sb3_latent_bonus.novelty`).
    :param action_entropy: a ``-beta log pi(a|s)`` reward bonus instead (``entropy_beta``;
        ``entropy_bounded``: of the action squashed into the box, see
        :class:`~sb3_latent_bonus.callbacks.ActionEntropyBonusCallback`).
    """

    name: str
    summary: str
    feature: FeatureChoice | None = None
    density: str = "vae"
    action_entropy: bool = False

    @property
    def needs_encoder(self) -> bool:
        """True if phi is the learned encoder (a run needs ``encoder=PATH``)."""
        return self.name == "latent"

    @property
    def state_bonus(self) -> bool:
        """True for the methods with a state bonus (a novelty model over phi(s))."""
        return self.feature is not None

    def apply(
        self,
        venv: VecEnv,
        layout: PusherLayout,
        encoder: str | None = None,
        beta: float | dict[str, Any] = 0.1,
        success_threshold: float | None = None,
        entropy_beta: float = 0.01,
        entropy_bounded: bool = False,
        **bonus_kwargs: Any,
    ) -> Setup:
        """Set the method up on ``venv`` (raw observations, no VecNormalize yet)."""
        if self.feature is not None:
            wrapped = VecLatentEntropyBonus(
                venv,
                encoder=self.feature(encoder, layout),
                beta=beta,
                success_threshold=success_threshold,
                **{"density": self.density, **bonus_kwargs},
            )
            return Setup(wrapped, [VAERetrainCallback()])
        if self.action_entropy:
            return Setup(venv, [ActionEntropyBonusCallback(entropy_beta, bounded=entropy_bounded)])
        return Setup(venv)


def _encoder(encoder: str | None, layout: PusherLayout) -> EncoderSpec:
    if not encoder:
        raise ValueError("method 'latent' needs encoder=PATH (from train-encoder)")
    return encoder


METHODS: dict[str, Method] = {
    m.name: m
    for m in (
        Method("latent", "ours: a VAE bonus over the learned encoder's z", feature=_encoder),
        Method(
            "oracle", "a VAE bonus over o_0, the object of interest's position", feature=lambda e, lay: lay.interest
        ),
        Method("full", "a VAE bonus over the full state", feature=lambda e, lay: None),
        Method("action_entropy", "a -beta log pi(a|s) reward bonus (every algorithm)", action_entropy=True),
        Method("none", "no bonus"),
        Method("rnd", "RND (Burda et al., 2018) over the full state", feature=lambda e, lay: None, density="rnd"),
        Method(
            "re3",
            "RE3 (Seo et al., 2021): k-NN distance over a random encoder of the full state",
            feature=lambda e, lay: None,
            density="re3",
        ),
    )
}


def get_method(name: str) -> Method:
    """The row of :data:`METHODS` called ``name``; ``ValueError`` naming the choices otherwise."""
    if name not in METHODS:
        raise ValueError(f"method must be one of {list(METHODS)}, got {name!r}")
    return METHODS[name]
