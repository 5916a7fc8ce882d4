"""Gymnasium wrappers that add an :class:`~sgeval.rewards.IntrinsicReward` to the reward."""

from sgeval.wrappers._obs import check_encodable, module_observation_space
from sgeval.wrappers.single import IntrinsicRewardWrapper, build_module
from sgeval.wrappers.vector import VectorIntrinsicRewardWrapper, unbatch_info

__all__ = [
    "IntrinsicRewardWrapper",
    "VectorIntrinsicRewardWrapper",
    "build_module",
    "check_encodable",
    "module_observation_space",
    "unbatch_info",
]
