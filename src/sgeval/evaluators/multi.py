"""Several sensors, each with its own :class:`SensorEvaluator`, combined per action (A11)."""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Literal, TypeVar

import numpy as np

from sgeval._validation import as_finite_array, check_choice, check_int
from sgeval.errors import ConfigError, InputError, describe
from sgeval.evaluators.constants import CommonConstants
from sgeval.evaluators.sensor import Evaluation, SensorEvaluator

__all__ = ["MultiSensorEvaluator", "combine_rewards"]

Combine = Literal["mean", "min"]
_T = TypeVar("_T")


def combine_rewards(rewards: Any, *, combine: Combine = "mean") -> float:
    """Ambiguity A11: one reward from the per-sensor rewards (shape ``(n_sensors,)``).

    ``"mean"`` (default) averages them; ``"min"`` takes the worst (danger first).

    Example:
        >>> combine_rewards([1.0, -0.5]), combine_rewards([1.0, -0.5], combine="min")
        (0.25, -0.5)
    """
    check_choice("combine", combine, ("mean", "min"))
    r = as_finite_array("rewards", rewards, ndim=1)
    return float(r.mean() if combine == "mean" else r.min())


class MultiSensorEvaluator:
    """One evaluator per sensor; the action's reward combines theirs (A11).

    Args:
        n_sensors: number of sensors (>= 1).
        method: the method of every sensor (see :class:`SensorEvaluator`).
        predictor: a predictor name, or a sequence of predictor objects, one per sensor
            (an object is never shared between sensors).
        constants: one constants object for all sensors, or a sequence, one per sensor.
        combine: ``"mean"`` (default) or ``"min"`` of the per-sensor rewards.

    Example:
        >>> import numpy as np
        >>> ev = MultiSensorEvaluator(2, method="prototype", predictor="mean")
        >>> R, recs = ev.evaluate_action(np.zeros((2, 10)) + [[0.1], [0.2]])
        >>> len(recs), bool(-1 <= R <= 1)
        (2, True)
    """

    def __init__(
        self,
        n_sensors: int,
        method: str = "proposed",
        predictor: Any = "svr",
        constants: CommonConstants | Sequence[CommonConstants] | None = None,
        combine: Combine = "mean",
    ) -> None:
        self.n_sensors = check_int("n_sensors", n_sensors, minimum=1)
        self.method = method
        self.combine = check_choice("combine", combine, ("mean", "min"))
        preds = self._per_sensor("predictor", predictor, str)
        consts = self._per_sensor("constants", constants, (CommonConstants, type(None)))
        self.predictor = predictor
        self.constants = constants
        self.sensors = [
            SensorEvaluator(method, predictor=p, constants=c)
            for p, c in zip(preds, consts, strict=True)
        ]

    def _per_sensor(self, name: str, value: Any, scalar_types: Any) -> list[Any]:
        if isinstance(value, scalar_types):
            return [value] * self.n_sensors
        if isinstance(value, Sequence) and not isinstance(value, str):
            if len(value) != self.n_sensors:
                raise ConfigError(
                    f"{name} must give one entry per sensor ({self.n_sensors}), got {len(value)}"
                )
            objects = [v for v in value if name == "predictor" and not isinstance(v, str)]
            if len({id(v) for v in objects}) != len(objects):
                raise ConfigError(
                    "predictor objects cannot be shared between sensors: the sequence holds "
                    "the same object more than once"
                )
            return list(value)
        if name == "predictor":
            if self.n_sensors > 1:
                raise ConfigError(
                    "predictor objects cannot be shared between sensors: pass a name or a "
                    f"sequence of {self.n_sensors} predictors, got one {type(value).__name__}"
                )
            return [value]
        raise ConfigError(f"{name} must be a constants object or a sequence, got {value!r}")

    def reset(self) -> None:
        """Reset every sensor."""
        for s in self.sensors:
            s.reset()

    def _all_or_nothing(self, step: Callable[[], _T]) -> _T:
        # a sensor that fails after others succeeded: put every sensor back
        saved = [s.state_dict() for s in self.sensors]
        try:
            return step()
        except Exception:
            for s, st in zip(self.sensors, saved, strict=True):
                s.load_state_dict(st)
            raise

    def begin_action(self) -> None:
        """Begin an action on every sensor (on none if one of them refuses)."""

        def begin_all() -> None:
            for s in self.sensors:
                s.begin_action()

        self._all_or_nothing(begin_all)

    def observe(self, psi: Any) -> list[Evaluation]:
        """Evaluate one input vector, shape ``(n_sensors,)``; nothing changes if it is rejected."""
        x = self._check(psi, 1)
        return self._all_or_nothing(
            lambda: [s.observe(float(v)) for s, v in zip(self.sensors, x, strict=True)]
        )

    def end_action(self) -> float:
        """Close the action on every sensor and return the combined reward."""
        rewards = self._all_or_nothing(lambda: [s.end_action() for s in self.sensors])
        return combine_rewards(rewards, combine=self.combine)  # type: ignore[arg-type]

    def evaluate_action(self, psis: Any) -> tuple[float, list[Evaluation]]:
        """Evaluate one action, ``psis`` of shape ``(n_sensors, n_inputs)``; nothing
        changes if it is rejected (every row is checked before any is evaluated)."""
        x = self._check(psis, 2)
        results = self._all_or_nothing(
            lambda: [s.evaluate_action(row) for s, row in zip(self.sensors, x, strict=True)]
        )
        rewards = np.array([r for r, _ in results])
        return combine_rewards(rewards, combine=self.combine), [rec for _, rec in results]  # type: ignore[arg-type]

    def _check(self, value: Any, ndim: int) -> Any:
        x = as_finite_array("psi" if ndim == 1 else "psis", value, ndim=ndim)
        if x.shape[0] != self.n_sensors:
            raise InputError(
                f"{'psi' if ndim == 1 else 'psis'} must have {self.n_sensors} sensor rows, "
                f"got shape {x.shape}"
            )
        return x

    def state_dict(self) -> dict[str, Any]:
        """The state of every sensor."""
        return {"sensors": [s.state_dict() for s in self.sensors]}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`state_dict`: every sensor's state is validated and loaded into a
        copy first, and the sensors are replaced only when all of them loaded.

        Raises:
            ConfigError: naming the sensor and key; nothing changes.
        """
        if not isinstance(state, Mapping) or set(state) != {"sensors"}:
            raise ConfigError(
                f"state_dict must be a dict with the one key 'sensors', got {describe(state)}"
            )
        states = state["sensors"]
        if not isinstance(states, Sequence) or isinstance(states, str | bytes):
            raise ConfigError(f"state_dict['sensors'] must be a list, got {describe(states)}")
        if len(states) != self.n_sensors:
            raise ConfigError(
                f"state_dict['sensors'] must hold {self.n_sensors} sensors, got {len(states)}"
            )
        candidates = [copy.deepcopy(s) for s in self.sensors]
        for i, (c, st) in enumerate(zip(candidates, states, strict=True)):
            try:
                c.load_state_dict(st)
            except ConfigError as exc:
                raise ConfigError(f"state_dict['sensors'][{i}]: {exc}") from exc
        self.sensors = candidates
