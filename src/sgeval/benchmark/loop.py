"""One benchmark unit: one method, one seed, one environment, from reset to the last episode.

Every method drives the same tabular Q-learning agent over cells; only the reward
differs: ``r = r_task + weight * r_intrinsic`` (``r_intrinsic = 0`` for ``"none"``).
What each intrinsic module sees of a transition:

* ``count``: the cell index reached (``next_obs``), a table of visit counts.
* ``icm`` / ``rnd``: a float vector ``[one_hot(cell), features]``, the features being
  the environment's observation features (on NoisyTVGrid ``[row / h, col / w, tv_1..tv_k]``,
  the TV channels noisy on TV cells; VibrationGrid has no features, so the vector is the
  one-hot cell alone). Both modules divide their raw reward by its running std
  (``normalize=True``), so every bonus is of order one like SGE's ``R`` in ``[-1, 1]``
  and the count bonus in ``(0, 1]``.
* ``sge-*``: the sensor inputs of the action (``info["sensor"]``, ``(n_inputs,)``),
  evaluated by :class:`~sgeval.rewards.SGEReward` with an SVR predictor.

Each step: act, step the env, ``compute`` the intrinsic reward of the one transition,
``update`` the module every ``update_every`` steps on the transitions gathered since
its last update, then the Q-learning update. The first reset of the env is seeded; the
episodes after it continue the env's random stream, as Gymnasium recommends.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from sgeval.agents import QLearningAgent, QLearningConfig
from sgeval.errors import ConfigError
from sgeval.rewards import (
    CountReward,
    ICMReward,
    IntrinsicReward,
    RNDReward,
    SGEReward,
    TransitionBatch,
)

__all__ = [
    "ALL_METHODS",
    "BenchSeeds",
    "UnitParams",
    "bench_seeds",
    "make_module",
    "run_episodes",
]

#: Every method name, in table order.
ALL_METHODS: tuple[str, ...] = (
    "none",
    "count",
    "icm",
    "rnd",
    "sge-previous",
    "sge-prototype",
    "sge-proposed",
)

#: Torch threads used inside a unit: tiny MLPs gain nothing from more, and one thread
#: keeps the float results the same whatever the number of worker processes.
TORCH_THREADS = 1


@dataclass(frozen=True)
class BenchSeeds:
    """The three seeds of one unit, derived from the benchmark seed alone (not from the
    method), so every method starts from the same environment, agent and module draws."""

    env: int
    """Seed of the environment's first reset (sensor noise, TV features)."""
    agent: int
    """Seed of the Q-learning agent's generator (epsilon-greedy, tie-breaking)."""
    module: int
    """Seed of the intrinsic module's ``reset`` (network initialisation)."""


def bench_seeds(seed: int) -> BenchSeeds:
    """The env, agent and module seeds of benchmark seed ``seed``.

    ``numpy.random.SeedSequence(seed).spawn(3)``, each child's ``generate_state(1)[0]``:
    the first two children are exactly the (environment, agent) seeds of the
    reproduction runner (:func:`sgeval.paper.units.unit_seeds`), so an SGE method
    here and the same method in ``sgeval reproduce table9`` see the same streams.
    """
    children = np.random.SeedSequence(int(seed)).spawn(3)
    env, agent, module = (int(c.generate_state(1)[0]) for c in children)
    return BenchSeeds(env=env, agent=agent, module=module)


@dataclass(frozen=True)
class UnitParams:
    """Everything one unit needs besides the environment (plain data, picklable)."""

    method: str
    """One of :data:`ALL_METHODS`."""
    seed: int
    """The benchmark seed."""
    episodes: int
    """Episodes (trials) to run."""
    weight: float
    """Weight of the intrinsic reward for this method."""
    qlearning: QLearningConfig
    """The agent's settings."""
    engine: str
    """SVR engine of the SGE predictor (``"exact"`` or ``"fast"``)."""
    update_every: int
    """Steps between two ``update`` calls of the intrinsic module."""
    normalize_prediction_error: bool
    """Divide ICM's and RND's raw rewards by their running std."""


def _vector_space(dim: int) -> spaces.Box:
    return spaces.Box(-np.inf, np.inf, shape=(dim,), dtype=np.float32)


def make_sge_predictor(engine: str) -> Any:
    """The paper's SVR predictor with the chosen engine."""
    from sgeval.predictors import make_predictor

    return make_predictor("svr", engine=engine)


def make_module(
    params: UnitParams, n_cells: int, n_features: int, action_space: spaces.Space[Any]
) -> IntrinsicReward | None:
    """The intrinsic module of ``params.method`` (``None`` for ``"none"``).

    The module's own weight stays 1: the benchmark applies ``params.weight`` itself.
    """
    method = params.method
    if method == "none":
        return None
    if method == "count":
        return CountReward()
    dim = n_cells + n_features
    if method == "icm":
        return ICMReward(
            _vector_space(dim), action_space, normalize=params.normalize_prediction_error
        )
    if method == "rnd":
        return RNDReward(_vector_space(dim), normalize=params.normalize_prediction_error)
    if method.startswith("sge-"):
        return SGEReward(
            method=method.removeprefix("sge-"), predictor=make_sge_predictor(params.engine)
        )
    raise ConfigError(f"method must be one of {ALL_METHODS}, got {method!r}")


class _Encoder:
    """Observation -> (cell index, module input) for one environment kind."""

    def __init__(self, n_cells: int, features: Callable[[Any], NDArray[np.float32]] | None):
        self.n_cells = n_cells
        self.features = features

    def cell(self, obs: Any) -> int:
        return int(obs["cell"]) if isinstance(obs, dict) else int(obs)

    def vector(self, obs: Any) -> NDArray[np.float32]:
        feats = self.features(obs) if self.features is not None else np.zeros(0, np.float32)
        out = np.zeros(self.n_cells + feats.shape[0], dtype=np.float32)
        out[self.cell(obs)] = 1.0
        out[self.n_cells :] = feats
        return out


def run_episodes(
    env: Any,
    params: UnitParams,
    *,
    features: Callable[[Any], NDArray[np.float32]] | None = None,
    progress: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """Run one (method, seed) unit to the end and return its raw record.

    Args:
        env: a fresh (never reset) :class:`~sgeval.envs.NoisyTVGrid` or
            :class:`~sgeval.envs.VibrationGrid`; the unit seeds its first reset.
        params: the unit's parameters.
        features: ``obs -> float32 (k,)``, the observation features given to ICM and
            RND after the one-hot cell (``None``: no features).
        progress: called with the number of actions of each finished episode.

    Returns:
        A JSON-ready dict: ``episode_actions`` (per episode), ``episode_goal``
        (per episode, 1 when it ended at the goal), ``episode_tv_steps`` (per episode,
        actions ending on a TV cell), ``episode_intrinsic`` (per episode, the summed
        weighted intrinsic reward), ``first_goal_action`` (1-based
        index of the action that first reached the goal, ``None`` if never),
        ``tv_steps`` (actions ending on a TV cell, 0 where there is none),
        ``cells_visited``, ``mean_intrinsic`` (mean weighted intrinsic reward per
        action) and ``seeds``.
    """
    seeds = bench_seeds(params.seed)
    space = env.observation_space
    cell_space = space["cell"] if isinstance(space, spaces.Dict) else space
    if not isinstance(cell_space, spaces.Discrete):
        raise ConfigError(f"env must observe a Discrete cell index, got {cell_space!r}")
    n_cells = int(cell_space.n)
    agent = QLearningAgent.from_config(
        n_cells, int(env.action_space.n), params.qlearning, seed=seeds.agent
    )
    uses_vector = params.method in ("icm", "rnd")
    uses_sensor = params.method.startswith("sge-")
    with _torch_threads(params.method):
        first_obs, _ = env.reset(seed=seeds.env)
        enc = _Encoder(n_cells, features)
        n_features = int(enc.vector(first_obs).shape[0]) - n_cells
        module = make_module(params, n_cells, n_features, env.action_space)
        if module is not None:
            module.reset(seeds.module, n_envs=1)
        episode_actions: list[int] = []
        episode_goal: list[int] = []
        episode_tv: list[int] = []
        episode_intrinsic: list[float] = []
        first_goal: int | None = None
        tv_steps = 0
        visited: set[int] = set()
        total = 0
        intrinsic_sum = 0.0
        pending: list[TransitionBatch] = []
        for episode in range(params.episodes):
            obs = first_obs if episode == 0 else env.reset()[0]
            visited.add(enc.cell(obs))
            steps = ep_tv = 0
            ep_int = 0.0
            while True:
                s = enc.cell(obs)
                a = agent.act(s)
                next_obs, reward, terminated, truncated, info = env.step(a)
                s_next = enc.cell(next_obs)
                steps += 1
                total += 1
                visited.add(s_next)
                ep_tv += int(bool(info.get("at_tv", False)))
                r_int = 0.0
                if module is not None:
                    if uses_vector:
                        batch = TransitionBatch.from_single(
                            enc.vector(obs), np.int64(a), enc.vector(next_obs)
                        )
                    elif uses_sensor:
                        batch = TransitionBatch.from_single(
                            np.int64(s), np.int64(a), np.int64(s_next), sensors=info["sensor"]
                        )
                    else:
                        batch = TransitionBatch.from_single(
                            np.int64(s), np.int64(a), np.int64(s_next)
                        )
                    r_int = params.weight * float(module.compute(batch)[0, 0])
                    pending.append(batch)
                    if len(pending) >= params.update_every:
                        module.update(TransitionBatch.concatenate(pending))
                        pending = []
                ep_int += r_int
                agent.update(s, a, float(reward) + r_int, s_next, terminated=bool(terminated))
                obs = next_obs
                if terminated and first_goal is None:
                    first_goal = total
                if terminated or truncated:
                    break
            episode_actions.append(steps)
            episode_goal.append(int(bool(terminated)))
            episode_tv.append(ep_tv)
            episode_intrinsic.append(ep_int)
            tv_steps += ep_tv
            intrinsic_sum += ep_int
            if progress is not None:
                progress(steps)
    return {
        "method": params.method,
        "seed": params.seed,
        "episode_actions": episode_actions,
        "episode_goal": episode_goal,
        "episode_tv_steps": episode_tv,
        "episode_intrinsic": episode_intrinsic,
        "first_goal_action": first_goal,
        "tv_steps": tv_steps,
        "cells_visited": len(visited),
        "mean_intrinsic": intrinsic_sum / total if total else math.nan,
        "seeds": {"env": seeds.env, "agent": seeds.agent, "module": seeds.module},
    }


class _torch_threads:  # noqa: N801 (used as a context manager, reads like one)
    """Pin torch to :data:`TORCH_THREADS` threads for the neural methods, then restore."""

    def __init__(self, method: str) -> None:
        self.active = method in ("icm", "rnd")
        self.previous: int | None = None

    def __enter__(self) -> None:
        if self.active:
            import torch

            self.previous = torch.get_num_threads()
            torch.set_num_threads(TORCH_THREADS)

    def __exit__(self, *exc: object) -> None:
        if self.active and self.previous is not None:
            import torch

            torch.set_num_threads(self.previous)
