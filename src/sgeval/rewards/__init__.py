"""Intrinsic rewards behind one interface: SGE, ICM, RND and a count bonus.

Every module is an :class:`IntrinsicReward`: configure it in the constructor,
``reset(seed)`` it, then ``compute(batch)`` / ``update(batch)`` on
:class:`TransitionBatch` objects of leading shape ``(n_steps, n_envs)``.
ICM and RND need PyTorch (``pip install sgeval[torch]``), imported only when
they are reset.
"""

from sgeval.rewards.base import IntrinsicReward, TransitionBatch
from sgeval.rewards.count import CountReward, default_key
from sgeval.rewards.icm import ICMReward
from sgeval.rewards.moments import RunningMoments, combine_moments, moments_std, update_moments
from sgeval.rewards.rnd import RNDReward
from sgeval.rewards.sge import SGEReward

__all__ = [
    "CountReward",
    "ICMReward",
    "IntrinsicReward",
    "RNDReward",
    "RunningMoments",
    "SGEReward",
    "TransitionBatch",
    "combine_moments",
    "default_key",
    "moments_std",
    "update_moments",
]
