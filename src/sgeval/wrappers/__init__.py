"""Gymnasium wrappers that add an :class:`~sgeval.rewards.IntrinsicReward` to the reward."""

from sgeval.wrappers._obs import module_observation_space
from sgeval.wrappers.single import IntrinsicRewardWrapper
from sgeval.wrappers.vector import VectorIntrinsicRewardWrapper, unbatch_info

__all__ = [
    "IntrinsicRewardWrapper",
    "VectorIntrinsicRewardWrapper",
    "module_observation_space",
    "unbatch_info",
]
