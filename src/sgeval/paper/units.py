"""Units of work: one (experiment, method, seed, option set), run by a pure function.

:func:`run_unit` depends on nothing but its :class:`Unit`, so units can run in any
order, in any process or on any Ray worker, and give bit-identical results.

Seeds. A unit's seed ``s`` is expanded with ``numpy.random.SeedSequence(s).spawn(2)``
into two independent streams: the first seeds the environment (its sensor inputs), the
second the agent (epsilon-greedy draws). Neither depends on the method or the option
set, so for one seed every method and every sweep point gets the same stream of
uniform draws ``U``. In the corridor this means identical sensor inputs for every
method; in the grid the draws are identical too (the environment draws ``n_inputs``
values per action wherever the agent is), only the amplitudes differ once the methods'
routes part.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray
from tqdm.auto import tqdm

import sgeval.paper.diagnostics as diagnostics
from sgeval.agents import QLearningAgent
from sgeval.errors import ConfigError
from sgeval.evaluators import SensorEvaluator, apply_reading, constants_for
from sgeval.evaluators.constants import CommonConstants
from sgeval.paper.config import ExperimentConfig, SweepConfig, Table5Config, Table9Config
from sgeval.predictors import make_predictor
from sgeval.runs.result import Table, UnitResult, option_label

__all__ = [
    "Unit",
    "greedy_route",
    "make_constants",
    "make_corridor",
    "make_evaluator",
    "make_grid",
    "make_predictor_for",
    "make_units",
    "run_unit",
    "unit_seeds",
]


@dataclass(frozen=True)
class Unit:
    """One unit of work.

    Attributes:
        config: the experiment config with the option set's readings already applied.
        method: the evaluation method.
        seed: the seed (see the module docstring for what it seeds).
        options: the option set, ``((register id, reading), ...)``; empty outside sweeps.
    """

    config: Table5Config | Table9Config
    method: str
    seed: int
    options: tuple[tuple[str, str], ...] = ()

    @property
    def experiment(self) -> str:
        """``"table5"`` or ``"table9"``."""
        return self.config.experiment

    @property
    def option_label(self) -> str:
        """``"A1=additive,A7=ar-3"``, or ``"base"`` for the empty option set."""
        return option_label(self.options)

    @property
    def unit_id(self) -> str:
        """A file-name-safe id, unique within an experiment or sweep."""
        label = re.sub(r"[^A-Za-z0-9.=-]+", "_", self.option_label).replace("=", "-")
        return f"{self.experiment}_{self.method}_seed{self.seed}_{label}"


def unit_seeds(seed: int) -> tuple[int, int]:
    """``(environment seed, agent seed)`` derived from a unit's seed (32-bit each)."""
    env_ss, agent_ss = np.random.SeedSequence(seed).spawn(2)
    return int(env_ss.generate_state(1)[0]), int(agent_ss.generate_state(1)[0])


def make_units(config: Table5Config | Table9Config | SweepConfig) -> list[Unit]:
    """Every unit of a config, in the canonical order (option set, method, seed)."""
    if isinstance(config, SweepConfig):
        units: list[Unit] = []
        for point in config.points():
            cfg = config.config_at(point)
            options = tuple(point.items())
            units.extend(Unit(cfg, m, s, options) for m in cfg.methods for s in cfg.seed_list)
        return units
    if not isinstance(config, Table5Config | Table9Config):
        raise ConfigError(
            "config must be a Table5Config, Table9Config or SweepConfig, got "
            f"{type(config).__name__}"
        )
    return [Unit(config, m, s) for m in config.methods for s in config.seed_list]


# -- builders ---------------------------------------------------------------------------
def make_constants(config: ExperimentConfig, method: str) -> CommonConstants:
    """The method's default constants with the config's constants readings applied."""
    constants = constants_for(method)()
    for rid, reading in config.readings.items():
        constants = apply_reading(constants, rid, reading)
    return constants


def make_predictor_for(config: ExperimentConfig) -> Any:
    """A new predictor as the config describes it.

    Raises:
        ConfigError: the predictor's module cannot be imported (e.g. not installed).
    """
    try:
        return make_predictor(config.predictor, **config.predictor_options())
    except ImportError as exc:
        raise ConfigError(
            f"predictor {config.predictor!r} is not available ({exc}); choose another predictor"
        ) from exc


def make_evaluator(config: ExperimentConfig, method: str) -> SensorEvaluator:
    """The unit's evaluator: method, predictor and constants from the config."""
    return SensorEvaluator(
        method, predictor=make_predictor_for(config), constants=make_constants(config, method)
    )


def make_corridor(config: Table5Config) -> Any:
    """The corridor environment of a Table 5 config."""
    from sgeval.envs.corridor import VibrationCorridor

    return VibrationCorridor(
        config.layout,
        n_inputs=config.n_inputs,
        amplitudes=None if config.amplitudes is None else dict(config.amplitudes),
        signal=config.signal,
    )


def make_grid(config: Table9Config) -> Any:
    """The grid environment of a Table 9 config."""
    from sgeval.envs.grid import VibrationGrid

    return VibrationGrid(
        None if config.layouts is None else [list(lay) for lay in config.layouts],
        switch_after=config.switch_after,
        max_steps=config.max_steps,
        n_inputs=config.n_inputs,
        amplitudes=None if config.amplitudes is None else dict(config.amplitudes),
        signal=config.signal,
    )


def greedy_route(
    agent: QLearningAgent, layout: Any, max_steps: int
) -> tuple[list[tuple[int, int]], bool]:
    """Follow the greedy policy (:meth:`QLearningAgent.greedy`) from the layout's start.

    Walks the layout's own transition function (no environment, no random draws), at
    most ``max_steps`` actions.

    Returns:
        The cells visited, start first, and whether the goal was reached.
    """
    cell = layout.start
    cells = [cell]
    for _ in range(max_steps):
        cell, _hit = layout.step(cell, agent.greedy(layout.index(cell)))
        cells.append(cell)
        if cell == layout.goal:
            return cells, True
    return cells, False


# -- the two experiments ----------------------------------------------------------------
_RECORD_FIELDS = ("psi", "f", "D", "dG", "ES", "EP", "ET", "EC", "EF", "E")


def _run_table5(unit: Unit, progress: bool) -> UnitResult:
    cfg = cast(Table5Config, unit.config)
    env_seed, agent_seed = unit_seeds(unit.seed)
    env = make_corridor(cfg)
    evaluator = make_evaluator(cfg, unit.method)
    _obs, _info = env.reset(seed=env_seed)
    cells, zones, rewards = [], [], []
    records: dict[str, list[NDArray[np.float64]]] = {k: [] for k in _RECORD_FIELDS}
    terminated = truncated = False
    with tqdm(total=env.max_steps, desc=unit.unit_id, disable=not progress, leave=False) as bar:
        while not (terminated or truncated):
            obs, _r, terminated, truncated, info = env.step(0)
            R, rec = evaluator.evaluate_action(info["sensor"])
            cells.append(int(obs))
            zones.append(info["vibration"])
            rewards.append(R)
            for k in _RECORD_FIELDS:
                records[k].append(np.asarray(getattr(rec, k), dtype=np.float64))
            bar.update(1)
    n_actions = len(cells)
    n = cfg.n_inputs
    inputs: Table = {
        "cell": np.repeat(np.asarray(cells, dtype=np.int64), n),
        "vibration": np.repeat(np.asarray(zones, dtype="<U1"), n),
        "action": np.repeat(np.arange(1, n_actions + 1, dtype=np.int64), n),
        "input": np.tile(np.arange(n, dtype=np.int64), n_actions),
    }
    inputs.update({k: np.concatenate(v) for k, v in records.items()})
    actions: Table = {
        "action": np.arange(1, n_actions + 1, dtype=np.int64),
        "cell": np.asarray(cells, dtype=np.int64),
        "vibration": np.asarray(zones, dtype="<U1"),
        "R": np.asarray(rewards, dtype=np.float64),
    }
    trials: Table = {
        "trial": np.array([1], dtype=np.int64),
        "actions": np.array([n_actions], dtype=np.int64),
        "reached_goal": np.array([bool(terminated)]),
        "mean_R": np.array([float(np.mean(rewards))]),
        "mean_E": np.array([float(np.mean(inputs["E"]))]),
    }
    return UnitResult(
        unit.unit_id,
        unit.experiment,
        unit.method,
        unit.seed,
        unit.options,
        {"trials": trials, "inputs": inputs, "actions": actions},
        {"env_seed": env_seed, "agent_seed": agent_seed},
    )


def _run_table9(unit: Unit, progress: bool, report: Callable[..., None] | None) -> UnitResult:
    cfg = cast(Table9Config, unit.config)
    env_seed, agent_seed = unit_seeds(unit.seed)
    env = make_grid(cfg)
    agent = QLearningAgent.from_config(
        int(env.observation_space.n), int(env.action_space.n), cfg, seed=agent_seed
    )
    # One evaluator for the whole run: the stream state (habituation, no-change counter,
    # error window) carries across actions and trials; the predictor is reset per action.
    evaluator = make_evaluator(cfg, unit.method)
    weight = cfg.sge_weight
    T = cfg.trials
    layout_idx = np.zeros(T, dtype=np.int64)
    n_act = np.zeros(T, dtype=np.int64)
    goal = np.zeros(T, dtype=bool)
    ret = np.zeros(T, dtype=np.float64)
    task_ret = np.zeros(T, dtype=np.float64)
    mean_R = np.zeros(T, dtype=np.float64)
    walls = np.zeros(T, dtype=np.int64)
    act_cols: dict[str, list[Any]] = {
        k: [] for k in ("trial", "step", "cell", "action", "r_task", "R")
    }
    routes: dict[str, Any] = {}
    layouts = env.layouts
    # Diagnostics (they read no random stream): Q of the moves into the cells each switch
    # changes, after every trial; max Q and visits per cell at the snapshot trials.
    # moves_at[i]: the moves the switch into layout i changes (layout indices only grow)
    moves_at = {
        i: diagnostics.changed_moves(layouts[i - 1], layouts[i]) for i in range(1, len(layouts))
    }
    traced = [m for i in sorted(moves_at) for m in moves_at[i]]
    trace_q: list[NDArray[np.float64]] = []
    snaps = set(diagnostics.snapshot_trials(T, cfg.switch_after))
    snap_rows: dict[str, list[Any]] = {k: [] for k in ("trial", "state", "max_q", "visits")}
    visits = np.zeros(agent.n_states, dtype=np.int64)
    with tqdm(total=T, desc=unit.unit_id, disable=not progress, leave=False) as bar:
        for t in range(T):
            s, _info = env.reset(seed=env_seed if t == 0 else None)
            layout_idx[t] = env.layout_index
            if t > 0 and layout_idx[t] != layout_idx[t - 1]:
                diagnostics.apply_switch_counterfactuals(
                    agent,
                    moves_at[int(layout_idx[t])],
                    epsilon_after_switch=cfg.epsilon_after_switch,
                    reset_changed_q=cfg.reset_changed_q,
                )
            visits[int(s)] += 1
            total = task = sum_R = 0.0
            steps = n_walls = 0
            terminated = truncated = False
            while not (terminated or truncated):
                a = agent.act(s)
                s_next, r_task, terminated, truncated, info = env.step(a)
                R, _rec = evaluator.evaluate_action(info["sensor"])
                r = r_task + weight * R
                agent.update(s, a, r, s_next, terminated)
                if cfg.record_actions:
                    for k, v in zip(
                        act_cols, (t + 1, steps + 1, int(s_next), a, r_task, R), strict=True
                    ):
                        act_cols[k].append(v)
                s = s_next
                visits[int(s)] += 1
                steps += 1
                total += r
                task += r_task
                sum_R += R
                n_walls += bool(info["wall_hit"])
            n_act[t], goal[t], ret[t], task_ret[t] = steps, terminated, total, task
            mean_R[t], walls[t] = sum_R / steps, n_walls
            trace_q.append(np.array([agent.q[m.state, m.action] for m in traced]))
            if t + 1 in snaps:
                for k, v in (
                    ("trial", np.full(agent.n_states, t + 1)),
                    ("state", np.arange(agent.n_states)),
                    ("max_q", agent.q.max(axis=1)),
                    ("visits", visits.copy()),
                ):
                    snap_rows[k].append(v)
                visits[:] = 0
            if t + 1 == cfg.switch_after:
                routes["switch"] = _route(agent, env, cfg.max_steps, t + 1)
            bar.update(1)
            if report is not None:
                report(unit.unit_id, t + 1, final=t + 1 == T)
    tables: dict[str, Table] = {
        "trials": {
            "trial": np.arange(1, T + 1, dtype=np.int64),
            "layout": layout_idx,
            "actions": n_act,
            "reached_goal": goal,
            "return": ret,
            "task_return": task_ret,
            "mean_R": mean_R,
            "wall_hits": walls,
        }
    }
    tables["q_trace"] = _q_trace_table(traced, trace_q)
    tables["snapshots"] = {
        "trial": np.concatenate(snap_rows["trial"]).astype(np.int64),
        "state": np.concatenate(snap_rows["state"]).astype(np.int64),
        "max_q": np.concatenate(snap_rows["max_q"]).astype(np.float64),
        "visits": np.concatenate(snap_rows["visits"]).astype(np.int64),
    }
    if cfg.record_actions:
        dtypes = (np.int64, np.int64, np.int64, np.int64, np.float64, np.float64)
        tables["actions"] = {
            k: np.asarray(v, dtype=d) for (k, v), d in zip(act_cols.items(), dtypes, strict=True)
        }
    routes.setdefault("switch", None)  # no switch within the trials
    routes["end"] = _route(agent, env, cfg.max_steps, T)
    meta = {"env_seed": env_seed, "agent_seed": agent_seed, "routes": routes}
    return UnitResult(
        unit.unit_id, unit.experiment, unit.method, unit.seed, unit.options, tables, meta
    )


def _q_trace_table(
    traced: list[diagnostics.ChangedMove], trace_q: list[NDArray[np.float64]]
) -> Table:
    """Long form: one row per (trial, changed move)."""
    n_trials, n_moves = len(trace_q), len(traced)
    q = np.vstack(trace_q) if n_moves else np.zeros((n_trials, 0))
    return {
        "trial": np.repeat(np.arange(1, n_trials + 1, dtype=np.int64), n_moves),
        "move": np.tile(np.asarray([m.label for m in traced], dtype=str), n_trials),
        "kind": np.tile(np.asarray([m.kind for m in traced], dtype=str), n_trials),
        "state": np.tile(np.asarray([m.state for m in traced], dtype=np.int64), n_trials),
        "action": np.tile(np.asarray([m.action for m in traced], dtype=np.int64), n_trials),
        "q": q.reshape(-1).astype(np.float64),
    }


def _route(agent: QLearningAgent, env: Any, max_steps: int, trial: int) -> dict[str, Any]:
    cells, reached = greedy_route(agent, env.layout, max_steps)
    return {
        "trial": trial,
        "layout_index": int(env.layout_index),
        "cells": [list(c) for c in cells],
        "reached_goal": reached,
    }


def run_unit(
    unit: Unit, *, progress: bool = False, report: Callable[..., None] | None = None
) -> UnitResult:
    """Run one unit; a pure function of ``unit`` (``progress`` and ``report`` only tell
    how far it is: a bar in this process, and ``report(unit_id, trials_done)`` after each
    Table 9 trial, e.g. a :class:`~sgeval.runs.progress.ProgressFile`).

    Table 9: one Q-learning run of ``trials`` trials; per trial the layout index, the
    number of actions, whether the goal was reached, the return (``r_task + sge_weight
    * R`` summed), the task return, the mean ``R`` and the wall hits; the greedy route
    at the end of trial ``switch_after`` and at the end.

    Table 5: one walk of the corridor; every input's ``psi, f, D, dG, ES, EP, ET, EC,
    EF, E`` with its cell, vibration, action and input index.
    """
    if not isinstance(unit, Unit):
        raise ConfigError(f"unit must be a Unit, got {type(unit).__name__}")
    start = time.perf_counter()
    result = (
        _run_table5(unit, progress)
        if unit.experiment == "table5"
        else _run_table9(unit, progress, report)
    )
    result.meta["wall_s"] = time.perf_counter() - start
    return result
