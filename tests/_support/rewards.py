"""Shared batch factories for the intrinsic-reward tests."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from gymnasium import spaces

from sgeval.rewards import (
    CountReward,
    ICMReward,
    IntrinsicReward,
    RNDReward,
    SGEReward,
    TransitionBatch,
)

OBS_SPACE = spaces.Box(-3.0, 3.0, shape=(3,), dtype=np.float32)
ACT_SPACE = spaces.Discrete(3)
N_INPUTS = 20


def random_batch(
    rng: np.random.Generator, n_steps: int = 4, n_envs: int = 2, *, discrete_obs: int = 0
) -> TransitionBatch:
    """A batch of random transitions with sensors (noise of amplitude 2.5)."""
    if discrete_obs:
        obs = rng.integers(0, discrete_obs, size=(n_steps, n_envs))
        nxt = rng.integers(0, discrete_obs, size=(n_steps, n_envs))
    else:
        # Few distinct values so the count table sees repeats.
        obs = rng.integers(-1, 2, size=(n_steps, n_envs, 3)).astype(np.float32)
        nxt = rng.integers(-1, 2, size=(n_steps, n_envs, 3)).astype(np.float32)
    return TransitionBatch(
        obs=obs,
        actions=rng.integers(0, 3, size=(n_steps, n_envs)),
        next_obs=nxt,
        sensors=2.5 * rng.uniform(-1.0, 1.0, size=(n_steps, n_envs, N_INPUTS)),
    )


def batch_stream(seed: int, n: int, **kw: int) -> list[TransitionBatch]:
    rng = np.random.default_rng(seed)
    return [random_batch(rng, **kw) for _ in range(n)]


Factory = Callable[..., IntrinsicReward]

FACTORIES: dict[str, Factory] = {
    "count": lambda **kw: CountReward(**kw),
    "icm": lambda **kw: ICMReward(OBS_SPACE, ACT_SPACE, **kw),
    "rnd": lambda **kw: RNDReward(OBS_SPACE, **kw),
    # The "last" predictor keeps these interface tests fast; SVR runs in test_sge_reward.
    "sge": lambda **kw: SGEReward("proposed", predictor="last", **kw),
}


def run(module: IntrinsicReward, batches: list[TransitionBatch]) -> list[np.ndarray]:
    """compute then update on each batch; the list of outputs."""
    out = []
    for b in batches:
        out.append(module.compute(b))
        module.update(b)
    return out
