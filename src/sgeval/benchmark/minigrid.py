"""The MiniGrid benchmark: PPO (Stable-Baselines3) with none, count, ICM, RND or SGE.

Pre-registered in ``docs/benchmark.md`` ("MiniGrid benchmark"). Each unit is one
(environment, arm, seed): PPO learns ``frames`` environment frames on ``n_envs``
copies of the environment, the intrinsic reward added at the rollout level by
:class:`~sgeval.integrations.sb3.IntrinsicRewardCallback`. The environments are
MiniGrid's DoorKey-5x5 and its noisy-TV variant (:class:`NoisyTVTile`): one tile whose
observation changes at random at every step, as in RIDE and AMA. SGE reads a
:class:`~sgeval.adapters.MotionSensor` on the agent's position; the other arms read
the 7x7x3 symbolic image (``minigrid.wrappers.ImgObsWrapper``).

Metrics per unit: ``success_rate`` (share of successful episodes among those that
end in the last 20% of the frames) and ``frames_to_threshold`` (the first frame at
which the success rate of the last ``window`` episodes reaches ``threshold``; the
budget ``frames`` when it never does, a censored value). Summaries: mean and 95%
Student t CI over seeds (:func:`~sgeval.benchmark.stats.mean_ci`).

Needs ``pip install sgeval[sb3,minigrid]``. Command line: ``sgeval bench minigrid``
(:mod:`sgeval.cli.bench`).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from tqdm.auto import tqdm

from sgeval._config import Constraints, Interval, Options, SeedRange, TupleOf, setting
from sgeval.benchmark.stats import mean_ci
from sgeval.errors import ConfigError
from sgeval.predictors import PREDICTORS
from sgeval.runs import RunSpec, TableFile, UnitResult
from sgeval.runs.provenance import package_versions

__all__ = [
    "MINIGRID_ARMS",
    "MINIGRID_ENVS",
    "MiniGridBenchConfig",
    "MiniGridUnit",
    "NoisyTVTile",
    "episode_metrics",
    "make_minigrid_env",
    "make_minigrid_units",
    "minigrid_spec",
    "run_minigrid_unit",
    "summarize_minigrid",
    "unit_metrics",
]

#: Benchmark environment name -> (MiniGrid id, whether it has the noisy-TV tile).
MINIGRID_ENVS: dict[str, tuple[str, bool]] = {
    "doorkey": ("MiniGrid-DoorKey-5x5-v0", False),
    "doorkey-tv": ("MiniGrid-DoorKey-5x5-v0", True),
}
#: The arms: the intrinsic reward added to PPO (``none``: PPO alone).
MINIGRID_ARMS = ("none", "count", "icm", "rnd", "sge-proposed")


class NoisyTVTile(gym.ObservationWrapper[Any, Any, Any]):
    """A noisy TV: one grid tile whose observation is random at every step.

    While the tile at ``cell = (x, y)`` lies in the agent's view, its triple in
    ``obs["image"]`` (object, colour, state) is replaced by a fresh draw (object from
    the movable kinds, colour from all six, state 0) at every step. The grid itself
    is unchanged, so the task is the same; only the observation is unpredictable. The
    draws come from a generator reseeded by ``reset(seed=s)``.

    Args:
        env: a MiniGrid env with its default Dict observation.
        cell: ``(x, y)`` of the tile (default: bottom-left inner cell).
    """

    def __init__(self, env: gym.Env[Any, Any], cell: tuple[int, int] | None = None) -> None:
        super().__init__(env)
        self.cell = cell
        self._rng = np.random.default_rng(0)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset the env; a seed also reseeds the TV."""
        if seed is not None:
            self._rng = np.random.default_rng([seed, 7])
        return super().reset(seed=seed, options=options)

    def observation(self, observation: Any) -> Any:
        """``observation`` with the TV tile's triple redrawn when it is in view."""
        base: Any = self.env.unwrapped
        x, y = self.cell if self.cell is not None else (1, int(base.height) - 2)
        where = base.relative_coords(x, y)
        if where is None:
            return observation
        image = np.array(observation["image"], copy=True)
        # object kinds 4-8 (door, key, ball, box, goal), any colour, state 0
        image[where[0], where[1]] = (
            self._rng.integers(4, 9),
            self._rng.integers(0, 6),
            0,
        )
        return {**observation, "image": image}


@dataclass(frozen=True)
class MiniGridBenchConfig(SeedRange):
    """One run of the MiniGrid benchmark (the defaults are the pre-registered design)."""

    _parameter_constraints: ClassVar[Constraints] = {
        "envs": [TupleOf(tuple(MINIGRID_ENVS))],
        "arms": [TupleOf(MINIGRID_ARMS)],
        "seeds": [Interval(int, 1, None)],
        "frames": [Interval(int, 1, None)],
        "n_envs": [Interval(int, 1, None)],
        "n_steps": [Interval(int, 1, None)],
        "weight": [Interval(float, 0, None, closed="neither")],
        "sge_inputs": [Interval(int, 1, None)],
        "sge_noise": [Interval(float, 0, None)],
        "sge_predictor": [Options(tuple(PREDICTORS))],
        "threshold": [Interval(float, 0, 1, closed="right")],
        "window": [Interval(int, 1, None)],
    }

    envs: tuple[str, ...] = setting(
        ("doorkey", "doorkey-tv"), "Benchmark environments, keys of :data:`MINIGRID_ENVS`."
    )
    arms: tuple[str, ...] = setting(MINIGRID_ARMS, "Arms, from :data:`MINIGRID_ARMS`.")
    seeds: int = setting(5, "Seeds per (env, arm), >= 1 (>= 2 for a confidence interval).")
    frames: int = setting(
        60_000, "Environment frames per unit (over all ``n_envs``), >= ``n_envs * n_steps``."
    )
    n_envs: int = setting(4, "Parallel envs per PPO (a ``DummyVecEnv``), >= 1.")
    n_steps: int = setting(128, "PPO rollout length per env, >= 1.")
    weight: float = setting(0.1, "Weight of the intrinsic reward (every arm but ``none``), > 0.")
    sge_inputs: int = setting(20, "MotionSensor readings per action (SGE's inputs), >= 1.")
    sge_noise: float = setting(0.05, "MotionSensor noise std, >= 0.")
    sge_predictor: str = setting("svr", "SGE's predictor name (the paper's is ``svr``).")
    threshold: float = setting(
        0.8, "Success rate that ``frames_to_threshold`` waits for, in (0, 1]."
    )
    window: int = setting(20, "Episodes in the rolling success rate, >= 1.")

    def _check_fields(self) -> None:
        super()._check_fields()
        if self.frames < self.n_envs * self.n_steps:
            raise ConfigError(
                f"frames must be >= n_envs * n_steps = {self.n_envs * self.n_steps} (one "
                f"rollout), got frames={self.frames!r}"
            )

    @classmethod
    def smoke(cls, **changes: Any) -> MiniGridBenchConfig:
        """A tiny budget to check the pipeline (2 seeds, 1,024 frames): no result."""
        base: dict[str, Any] = {
            "seeds": 2,
            "frames": 1024,
            "n_envs": 2,
            "n_steps": 128,
            "sge_predictor": "last",
        }
        base.update(changes)
        return cls(**base)


def make_minigrid_env(env_name: str, cfg: MiniGridBenchConfig, seed: int) -> gym.Env[Any, Any]:
    """One benchmark env: MiniGrid (+ noisy TV) + MotionSensor + ImgObsWrapper."""
    from minigrid.wrappers import ImgObsWrapper

    from sgeval.adapters import MotionSensor

    env_id, tv = MINIGRID_ENVS[env_name]
    env: gym.Env[Any, Any] = gym.make(env_id)
    if tv:
        env = NoisyTVTile(env)
    env = MotionSensor(env, n_inputs=cfg.sge_inputs, noise=cfg.sge_noise, seed=seed)
    return ImgObsWrapper(env)


def _module(arm: str, cfg: MiniGridBenchConfig) -> Any:
    """The callback's module for ``arm``: a class or a zero-argument factory."""
    from sgeval.rewards import CountReward, ICMReward, RNDReward, SGEReward

    if arm == "count":
        return CountReward
    if arm == "icm":
        return ICMReward
    if arm == "rnd":
        return RNDReward
    return functools.partial(SGEReward, "proposed", predictor=cfg.sge_predictor)


def episode_metrics(
    ends: Sequence[tuple[int, bool]], frames: int, threshold: float, window: int
) -> dict[str, float]:
    """``success_rate`` and ``frames_to_threshold`` of one unit.

    Only the episodes that end within the budget count: SB3 finishes its last rollout,
    so a unit runs a few hundred frames past ``frames``.  ``frames_to_threshold`` is the
    frame of the first episode end at which the last ``window`` episodes (a full window:
    fewer have no rate) succeed at a rate of at least ``threshold``.

    Args:
        ends: ``(frame, success)`` of each episode end, in order.
        frames: the unit's budget.
        threshold, window: see :class:`MiniGridBenchConfig`.

    Example:
        >>> episode_metrics([(10, True), (20, False), (30, True), (40, True)], 35, 0.5, 2)
        {'success_rate': 1.0, 'frames_to_threshold': 20.0, 'episodes': 3.0}
    """
    kept = [(f, bool(s)) for f, s in ends if f <= frames]
    success = np.array([s for _, s in kept], dtype=float)
    late = [s for f, s in kept if f > 0.8 * frames]
    reached = float(frames)
    for i in range(window - 1, len(kept)):
        if success[i - window + 1 : i + 1].mean() >= threshold:
            reached = float(kept[i][0])
            break
    return {
        "success_rate": float(np.mean(late)) if late else 0.0,
        "frames_to_threshold": reached,
        "episodes": float(len(kept)),
    }


@dataclass(frozen=True)
class MiniGridUnit:
    """One (environment, arm, seed) unit of the MiniGrid benchmark."""

    config: MiniGridBenchConfig
    """The benchmark config."""
    env: str
    """A key of :data:`MINIGRID_ENVS`."""
    method: str
    """The arm, from :data:`MINIGRID_ARMS`."""
    seed: int
    """PPO's, the envs' (``seed + i`` for sub-env ``i``) and the MotionSensor's seed."""

    @property
    def unit_id(self) -> str:
        """A file-name-safe id, unique within a run."""
        return f"minigrid_{self.env}_{self.method}_seed{self.seed}"

    @property
    def options(self) -> tuple[tuple[str, str], ...]:
        """``(("env", env),)``, as the unit's file records it."""
        return (("env", self.env),)


def make_minigrid_units(cfg: MiniGridBenchConfig) -> list[MiniGridUnit]:
    """Every unit of ``cfg`` in the canonical order (env, arm, seed)."""
    return [
        MiniGridUnit(cfg, env_name, arm, seed)
        for env_name in cfg.envs
        for arm in cfg.arms
        for seed in cfg.seed_list
    ]


def run_minigrid_unit(
    unit: MiniGridUnit, *, progress: bool = False, report: Callable[..., None] | None = None
) -> UnitResult:
    """Train PPO on one (env, arm, seed); ``progress`` shows a bar over frames, and
    ``report(unit_id, frames_done, final=...)`` tells a parent process how far it is.

    Returns:
        a :class:`~sgeval.paper.units.UnitResult` whose table ``"episodes"`` holds
        the frame and success of every episode end, and whose ``meta`` holds
        :func:`episode_metrics` (``"metrics"``) and the wall time (``"seconds"``, not a
        result: it is the only field that differs between two runs of a unit).
    """
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env

    from sgeval.integrations.sb3 import IntrinsicRewardCallback

    cfg, env_name, arm, seed = unit.config, unit.env, unit.method, unit.seed
    torch.set_num_threads(1)
    start = time.perf_counter()
    venv = make_vec_env(
        lambda: make_minigrid_env(env_name, cfg, seed), n_envs=cfg.n_envs, seed=seed
    )
    ends: list[tuple[int, bool]] = []
    bar = tqdm(total=cfg.frames, desc=unit.unit_id, disable=not progress, leave=False)

    class Episodes(BaseCallback):
        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if "episode" in info:  # SB3's Monitor: MiniGrid pays > 0 only on success
                    ends.append((self.num_timesteps, float(info["episode"]["r"]) > 0))
            frames = min(self.num_timesteps, cfg.frames)
            bar.update(frames - bar.n)
            if report is not None:
                report(unit.unit_id, frames, final=frames == cfg.frames)
            return True

    callbacks: list[Any] = [Episodes()]
    if arm != "none":
        callbacks.append(IntrinsicRewardCallback(_module(arm, cfg), weight=cfg.weight))
    model = PPO("MlpPolicy", venv, n_steps=cfg.n_steps, seed=seed, device="cpu", verbose=0)
    try:
        model.learn(cfg.frames, callback=callbacks)
    finally:
        venv.close()
        bar.close()
    metrics = episode_metrics(ends, cfg.frames, cfg.threshold, cfg.window)
    table = {
        "frame": np.array([f for f, _ in ends], dtype=np.int64),
        "success": np.array([s for _, s in ends], dtype=bool),
    }
    return UnitResult(
        unit_id=unit.unit_id,
        experiment="minigrid",
        method=arm,
        seed=seed,
        options=unit.options,
        tables={"episodes": table},
        meta={"metrics": metrics, "seconds": time.perf_counter() - start},
    )


def unit_metrics(cfg: MiniGridBenchConfig, result: UnitResult) -> dict[str, float]:
    """:func:`episode_metrics` of a unit, from the episode ends its file stores (not from
    the metrics its ``meta`` recorded: a summary always applies the current definition)."""
    table = result.tables["episodes"]
    ends = list(zip(table["frame"].tolist(), table["success"].tolist(), strict=True))
    return episode_metrics(ends, cfg.frames, cfg.threshold, cfg.window)


def summarize_minigrid(cfg: MiniGridBenchConfig, results: Sequence[UnitResult]) -> dict[str, Any]:
    """``{"minigrid": {env: {arm: {metric: mean_ci | {"mean"}}}}}`` over the seeds, each
    with its ``per_seed`` values (a single seed gives only the mean), the metrics
    computed from the units' episode ends (:func:`unit_metrics`)."""
    summary: dict[str, Any] = {}
    for env_name in cfg.envs:
        for arm in cfg.arms:
            rows = [
                unit_metrics(cfg, r)
                for r in results
                if dict(r.options).get("env") == env_name and r.method == arm
            ]
            cells: dict[str, Any] = {}
            for key in ("success_rate", "frames_to_threshold"):
                values = [row[key] for row in rows]
                cell = mean_ci(values) if len(values) >= 2 else {"mean": values[0]}
                cells[key] = {**cell, "per_seed": values}
            summary.setdefault(env_name, {})[arm] = cells
    return {"minigrid": summary}


#: The benchmark's one table: the frame and success of every episode end of every unit.
TABLES = (TableFile("episodes", "episodes.csv"),)


def minigrid_spec(cfg: MiniGridBenchConfig) -> RunSpec:
    """The :class:`~sgeval.runs.RunSpec` of a MiniGrid run (what
    :func:`~sgeval.benchmark.run_benchmark` executes)."""
    units = make_minigrid_units(cfg)
    record = {
        "units": [
            {"unit_id": u.unit_id, "env": u.env, "arm": u.method, "seed": u.seed} for u in units
        ],
        "seed_derivation": "the unit's seed is PPO's seed, make_vec_env's (sub-env i gets "
        "seed + i) and the MotionSensor's",
        "ci": "95% Student t-interval over seeds: mean +- t(0.975, n-1) * s / sqrt(n), ddof=1",
        "versions": package_versions(("stable-baselines3", "minigrid", "torch")),
    }
    return RunSpec(
        kind="minigrid",
        what="benchmark",
        config=cfg,
        units=tuple(units),
        run=run_minigrid_unit,
        summarize=functools.partial(summarize_minigrid, cfg),
        record=record,
        tables=TABLES,
        steps_of=lambda u: u.config.frames,
        step_name="frame",
    )
