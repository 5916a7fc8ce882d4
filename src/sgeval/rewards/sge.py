"""Self-Generating Evaluation (Okada and Kurashige 2025) as an intrinsic reward."""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping
from typing import Any, ClassVar, Unpack

import numpy as np
from numpy.typing import NDArray

from sgeval._validation import MAX_INPUT, as_bounded_array, check_choice, check_int
from sgeval.errors import ConfigError, InputError, describe
from sgeval.rewards.base import IntrinsicReward, RewardOptions, TransitionBatch, check_state_keys

__all__ = ["SGEReward"]


class SGEReward(IntrinsicReward):
    """The SGE reward ``R`` in ``[-1, 1]`` of each action, from the sensor inputs it produced.

    One :class:`~sgeval.SensorEvaluator` per environment is created in :meth:`reset`
    (``n_envs`` given there, or taken from the first batch). For every valid
    transition, the sensor inputs that arrived during the action, shape
    ``(n_inputs,)``, are evaluated by that environment's evaluator
    (``evaluate_action``) and the reward is its ``R``. The inputs are found, in this
    order: ``sensor_fn(next_obs, info)`` when ``sensor_fn`` is given (``next_obs`` is the env's
    own observation, :meth:`TransitionBatch.env_obs`); else the batch's
    ``sensors[step, env]``; else ``info[sensor_key]``.

    SGE evaluates a *stream*: each evaluator's state (habituation, the no-change
    counter, the window of past prediction errors) advances as inputs arrive. So
    :meth:`compute` consumes the stream: call it exactly once per transition, in time
    order (steps in order, envs independent). :meth:`update` learns nothing (the
    predictor already learns inside each action, as in the paper) and only advances
    the decay counter.

    Components (per transition): ``"curiosity"`` (mean EC over the action's inputs),
    ``"fear"`` (mean EF), ``"fear_strength"`` (``1 - fear``: high means strong fear),
    ``"E"`` (mean E, Eq. 9) and ``"R"`` (the raw reward). EC
    and EF are NaN for ``method="previous"``, which has neither. In the paper's
    scale, *low* EF means strong fear (avoid), high EC means strong curiosity.

    Args:
        method: ``"proposed"``, ``"prototype"`` or ``"previous"``.
        predictor: a predictor name (``"svr"``, ...) or a predictor object; an object
            is deep-copied for every environment at each :meth:`reset`.
        constants: the method's constants dataclass (``None``: the paper's defaults).
        sensor_key: key of the sensor inputs in the info dict.
        sensor_fn: optional ``(next_obs, info) -> inputs (n_inputs,)``.
        n_sensors: sensors per env (default 1). With ``n > 1`` each env gets a
            :class:`~sgeval.evaluators.MultiSensorEvaluator` (rewards combined by their
            mean, A11), the inputs of an action must have shape ``(n, n_inputs)`` (e.g.
            from :class:`sgeval.adapters.ObservationSensor`), and the components are
            means over all sensors' inputs.
        weight, decay, normalize: see :class:`~sgeval.rewards.base.IntrinsicReward`.
    """

    name: ClassVar[str] = "sge"
    component_names: ClassVar[tuple[str, ...]] = ("curiosity", "fear", "fear_strength", "E", "R")
    reads_observations: ClassVar[bool] = False

    def __init__(
        self,
        method: str = "proposed",
        predictor: Any = "svr",
        constants: Any = None,
        *,
        sensor_key: str = "sensor",
        sensor_fn: Callable[[Any, Mapping[str, Any]], Any] | None = None,
        n_sensors: int = 1,
        **options: Unpack[RewardOptions],
    ) -> None:
        super().__init__(**options)
        from sgeval.evaluators import METHODS, constants_for
        from sgeval.predictors import PREDICTORS, check_predictor

        self.method = check_choice("method", method, METHODS)
        if isinstance(predictor, str):
            check_choice("predictor", predictor, tuple(PREDICTORS))
        else:
            check_predictor(predictor)
        self.predictor = predictor
        cls = constants_for(method)
        if constants is not None and type(constants) is not cls:
            raise ConfigError(
                f"constants for method {method!r} must be {cls.__name__}, got {describe(constants)}"
            )
        self.constants = constants
        if not isinstance(sensor_key, str):
            raise ConfigError(f"sensor_key must be a str, got {describe(sensor_key)}")
        self.sensor_key = sensor_key
        if sensor_fn is not None and not callable(sensor_fn):
            raise ConfigError(f"sensor_fn must be callable, got {describe(sensor_fn)}")
        self.sensor_fn = sensor_fn
        self.n_sensors = check_int("n_sensors", n_sensors, minimum=1)
        self._evaluators: list[Any] = []
        self._last_records: list[Any] = []
        self._batch: Any = None  # BatchedSensorEvaluator over _evaluators (n_envs > 1)

    @property
    def last_records(self) -> tuple[Any, ...]:
        """Per env, the :class:`~sgeval.evaluators.Evaluation` (arrays over the inputs) of
        its most recent evaluated action, or ``None`` if it has none yet: the
        input-by-input view behind the per-action components."""
        return tuple(self._last_records)

    @property
    def evaluators(self) -> tuple[Any, ...]:
        """The per-environment evaluators (empty before the first batch if ``n_envs``
        was not given to :meth:`reset`)."""
        return tuple(self._evaluators)

    def _make_evaluators(self, n_envs: int) -> None:
        from sgeval.evaluators import MultiSensorEvaluator, SensorEvaluator

        def predictor() -> Any:
            if isinstance(self.predictor, str):
                return self.predictor
            return copy.deepcopy(self.predictor)

        def evaluator() -> Any:
            if self.n_sensors == 1:
                return SensorEvaluator(
                    method=self.method, predictor=predictor(), constants=self.constants
                )
            preds = (
                predictor()
                if isinstance(self.predictor, str)
                else [predictor() for _ in range(self.n_sensors)]
            )
            return MultiSensorEvaluator(
                self.n_sensors, method=self.method, predictor=preds, constants=self.constants
            )

        self._evaluators = [evaluator() for _ in range(n_envs)]
        for ev in self._evaluators:
            ev.reset()
        self._last_records = [None] * n_envs
        self._n_envs = n_envs

    def _reset(self, seed: int) -> None:
        # SGE draws no random numbers; the seed is kept for the state_dict only.
        self._evaluators = []
        self._last_records = []
        if self._n_envs is not None:
            self._make_evaluators(self._n_envs)

    def _inputs(self, batch: TransitionBatch, t: int, e: int) -> NDArray[np.float64]:
        field = f"sensor inputs of transition (step {t}, env {e})"
        if self.sensor_fn is not None:
            raw = self.sensor_fn(batch.env_obs(t, e), batch.info(t, e))
        elif batch.sensors is not None:
            raw = batch.sensors[t, e]
        else:
            info = batch.info(t, e)
            if self.sensor_key not in info:
                raise InputError(
                    f"{field}: batch.sensors is None and info has no key {self.sensor_key!r} "
                    f"(keys: {sorted(info)}); pass sensors, sensor_key or sensor_fn"
                )
            raw = info[self.sensor_key]
        x = as_bounded_array(field, raw, bound=MAX_INPUT)
        if self.n_sensors > 1:
            if x.ndim != 2 or x.shape[0] != self.n_sensors or x.shape[1] == 0:
                raise InputError(
                    f"{field} must have shape (n_sensors={self.n_sensors}, n_inputs), "
                    f"got shape {x.shape}"
                )
            return x
        x = x.ravel()
        if x.shape[0] == 0:
            raise InputError(f"{field} must hold at least one input, got none")
        return x

    def _compute(
        self, batch: TransitionBatch
    ) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]]]:
        created = not self._evaluators
        n_envs_before = self._n_envs
        if created:
            self._make_evaluators(batch.n_envs)
        try:
            return self._compute_all_or_nothing(batch)
        except BaseException:
            if created:  # a rejected first batch leaves no evaluators behind
                self._evaluators, self._last_records = [], []
                self._n_envs = n_envs_before
            raise

    def _compute_all_or_nothing(
        self, batch: TransitionBatch
    ) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]]]:
        if batch.n_envs != len(self._evaluators):
            raise InputError(
                f"batch must have n_envs = {len(self._evaluators)} (one evaluator per env), "
                f"got n_envs = {batch.n_envs}"
            )
        shape = (batch.n_steps, batch.n_envs)
        comps = {name: np.full(shape, np.nan) for name in self.component_names}
        valid = batch.valid_mask
        # the whole batch is validated before any of it is evaluated
        todo = [
            (t, e, self._inputs(batch, t, e))
            for t in range(batch.n_steps)
            for e in range(batch.n_envs)
            if valid[t, e]
        ]
        saved = [ev.state_dict() for ev in self._evaluators]
        records = list(self._last_records)
        try:
            for t, e, R, rec in self._evaluate(todo):
                records[e] = rec
                comps["R"][t, e] = R
                # EC/EF are all NaN for "previous": plain mean keeps the NaN, no warning.
                if isinstance(rec, list):  # one per sensor
                    E, EC, EF = (np.mean([getattr(r, k) for r in rec]) for k in ("E", "EC", "EF"))
                else:  # the same sums as np.mean([rec.E]), without the list
                    E, EC, EF = rec.E.mean(), rec.EC.mean(), rec.EF.mean()
                comps["E"][t, e] = E
                comps["curiosity"][t, e] = EC
                comps["fear"][t, e] = EF
                comps["fear_strength"][t, e] = 1.0 - comps["fear"][t, e]
        except BaseException:
            for ev, st in zip(self._evaluators, saved, strict=True):
                ev.load_state_dict(st)
            raise
        self._last_records = records
        return comps["R"].copy(), comps

    def _evaluate(self, todo: list[tuple[int, int, Any]]) -> list[tuple[int, int, float, Any]]:
        """``(t, e, R, records)`` for each ``(t, e, inputs)``, in order.  With several
        single-sensor envs, the envs of one step run side by side in threads
        (:class:`~sgeval.evaluators.BatchedSensorEvaluator`: equal to the loop)."""
        if self.n_sensors != 1 or len(self._evaluators) < 2:
            return [(t, e, *self._evaluators[e].evaluate_action(x)) for t, e, x in todo]
        from sgeval.evaluators import BatchedSensorEvaluator

        evs = tuple(self._evaluators)
        batch = self._batch
        if (
            batch is None
            or len(batch) != len(evs)
            or any(a is not b for a, b in zip(batch.evaluators, evs, strict=True))
        ):
            if batch is not None:
                batch.close()
            batch = self._batch = BatchedSensorEvaluator(evs)
        out: list[tuple[int, int, float, Any]] = []
        for t in sorted({t for t, _, _ in todo}):
            row: list[Any] = [None] * len(evs)
            for tt, e, x in todo:
                if tt == t:
                    row[e] = x
            for e, res in enumerate(batch.evaluate_actions(row)):
                if res is not None:
                    out.append((t, e, res[0], res[1]))
        return out

    def _state_dict(self) -> dict[str, Any]:
        return {"evaluators": [copy.deepcopy(ev.state_dict()) for ev in self._evaluators]}

    def _load_state_dict(self, state: Mapping[str, Any]) -> None:
        check_state_keys("state['module']", state, ("evaluators",))
        if not isinstance(state["evaluators"], list | tuple):
            raise ConfigError(f"state['module'] must be {{'evaluators': [...]}}, got {state!r:.80}")
        states = list(state["evaluators"])
        if len(states) > 1_000_000:
            raise ConfigError(f"state['module']['evaluators'] is too long ({len(states)})")
        if states and len(states) != len(self._evaluators):
            self._make_evaluators(len(states))
        for ev, st in zip(self._evaluators, states, strict=True):
            ev.load_state_dict(st)
