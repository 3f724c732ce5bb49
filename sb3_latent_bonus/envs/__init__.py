"""Environments: the pymunk object-pusher family of the paper."""

from sb3_latent_bonus.envs.object_pusher import REWARD_TYPES, ObjectPusherEnv, goal_reward
from sb3_latent_bonus.envs.tasks import (
    NEW_TASK_ID_OFFSET,
    VALIDATION_TASK_ID_OFFSET,
    PusherGeometry,
    PusherLayout,
    PusherTask,
    SplitMix64,
    TaskSplit,
    sample_task,
    task_split,
    validation_tasks,
)

__all__ = [
    "NEW_TASK_ID_OFFSET",
    "REWARD_TYPES",
    "VALIDATION_TASK_ID_OFFSET",
    "ObjectPusherEnv",
    "PusherGeometry",
    "PusherLayout",
    "PusherTask",
    "SplitMix64",
    "TaskSplit",
    "goal_reward",
    "sample_task",
    "task_split",
    "validation_tasks",
]
