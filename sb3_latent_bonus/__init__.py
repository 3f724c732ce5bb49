"""sb3-latent-bonus: latent entropy exploration bonuses for Stable-Baselines3.

Implements "Learning latent state representation for speeding up exploration" (Vezzani,
Gupta, Natale, Abbeel, 2019) as gymnasium/VecEnv wrappers and SB3 callbacks.
"""

import gymnasium as gym

from sb3_latent_bonus.bonus import (
    BetaSchedule,
    BonusModel,
    ConstantBeta,
    ExponentialBeta,
    InversePowerBeta,
    LinearBeta,
    make_schedule,
)
from sb3_latent_bonus.callbacks import (
    ActionEntropyBonusCallback,
    BonusCheckpointCallback,
    VAERetrainCallback,
    find_bonus_models,
)
from sb3_latent_bonus.density import VAEDensity
from sb3_latent_bonus.envs import ObjectPusherEnv, PusherTask, sample_task, task_split
from sb3_latent_bonus.features import FeatureMap, IdentityFeatures, SliceFeatures
from sb3_latent_bonus.wrappers import LatentEntropyBonusWrapper, VecLatentEntropyBonus

__version__ = "0.1.0"

ENV_ID = "sb3_latent_bonus/ObjectPusher-v0"

if ENV_ID not in gym.registry:
    gym.register(
        id=ENV_ID,
        entry_point="sb3_latent_bonus.envs.object_pusher:ObjectPusherEnv",
        max_episode_steps=100,
    )

__all__ = [
    "ENV_ID",
    "ActionEntropyBonusCallback",
    "BetaSchedule",
    "BonusCheckpointCallback",
    "BonusModel",
    "ConstantBeta",
    "ExponentialBeta",
    "FeatureMap",
    "IdentityFeatures",
    "InversePowerBeta",
    "LatentEntropyBonusWrapper",
    "LinearBeta",
    "ObjectPusherEnv",
    "PusherTask",
    "SliceFeatures",
    "VAEDensity",
    "VAERetrainCallback",
    "VecLatentEntropyBonus",
    "__version__",
    "find_bonus_models",
    "make_schedule",
    "sample_task",
    "task_split",
]
