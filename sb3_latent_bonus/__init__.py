"""sb3-latent-bonus: latent entropy exploration bonuses for Stable-Baselines3.

Implements "Learning latent state representation for speeding up exploration" (Vezzani,
Gupta, Natale, Abbeel, 2019) as gymnasium/VecEnv wrappers and SB3 callbacks.

Importing the package loads the core only (no physics engine): the pusher environment family
is registered with Gymnasium by an entry-point string and imported when it is first made, or
when one of its names (``ObjectPusherEnv``, ``PusherTask``, ``sample_task``, ``task_split``) is
first read from this package.
"""

from __future__ import annotations

import importlib
from typing import Any

import gymnasium as gym

from sb3_latent_bonus.bonus import BonusModel
from sb3_latent_bonus.callbacks import (
    ActionEntropyBonusCallback,
    BonusCheckpointCallback,
    GaussianOnSuccess,
    MaxActionStd,
    RolloutLengthOnSuccess,
    SelfImitationCallback,
    SettingsOnSuccess,
    VAERetrainCallback,
    find_bonus_models,
    sde_to_gaussian,
)
from sb3_latent_bonus.data import PriorTaskDataset, RolloutLogger
from sb3_latent_bonus.density import VAEDensity
from sb3_latent_bonus.encoder import MultiHeadRewardNet, train_encoder
from sb3_latent_bonus.episodes import SuccessGate
from sb3_latent_bonus.features import FeatureMap, IdentityFeatures, SliceFeatures
from sb3_latent_bonus.schedules import (
    BetaSchedule,
    ConstantBeta,
    ExponentialBeta,
    InversePowerBeta,
    LinearBeta,
    make_schedule,
)
from sb3_latent_bonus.wrappers import LatentEntropyBonusWrapper, VecLatentEntropyBonus

__version__ = "0.4.0"

ENV_ID = "sb3_latent_bonus/ObjectPusher-v0"

if ENV_ID not in gym.registry:
    gym.register(
        id=ENV_ID,
        entry_point="sb3_latent_bonus.envs.object_pusher:ObjectPusherEnv",
        max_episode_steps=100,
    )

#: Names of the pusher family, imported on first use (they load pymunk).
_ENV_NAMES = {
    "ObjectPusherEnv": "sb3_latent_bonus.envs.object_pusher",
    "PusherTask": "sb3_latent_bonus.envs.tasks",
    "sample_task": "sb3_latent_bonus.envs.tasks",
    "task_split": "sb3_latent_bonus.envs.tasks",
}


def __getattr__(name: str) -> Any:
    if name in _ENV_NAMES:
        return getattr(importlib.import_module(_ENV_NAMES[name]), name)
    raise AttributeError(f"module 'sb3_latent_bonus' has no attribute {name!r}")


__all__ = [
    "ENV_ID",
    "ActionEntropyBonusCallback",
    "BetaSchedule",
    "BonusCheckpointCallback",
    "BonusModel",
    "ConstantBeta",
    "ExponentialBeta",
    "FeatureMap",
    "GaussianOnSuccess",
    "IdentityFeatures",
    "InversePowerBeta",
    "LatentEntropyBonusWrapper",
    "LinearBeta",
    "MaxActionStd",
    "MultiHeadRewardNet",
    "ObjectPusherEnv",
    "PriorTaskDataset",
    "PusherTask",
    "RolloutLengthOnSuccess",
    "RolloutLogger",
    "SelfImitationCallback",
    "SettingsOnSuccess",
    "SliceFeatures",
    "SuccessGate",
    "VAEDensity",
    "VAERetrainCallback",
    "VecLatentEntropyBonus",
    "__version__",
    "find_bonus_models",
    "make_schedule",
    "sample_task",
    "sde_to_gaussian",
    "task_split",
    "train_encoder",
]
