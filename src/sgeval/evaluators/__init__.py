"""Stateful evaluators: one sensor (:class:`SensorEvaluator`) or several
(:class:`MultiSensorEvaluator`)."""

from sgeval.evaluators.batched import BatchedSensorEvaluator
from sgeval.evaluators.constants import (
    REGISTER,
    CommonConstants,
    PreviousConstants,
    ProposedConstants,
    PrototypeConstants,
    apply_reading,
    constants_for,
)
from sgeval.evaluators.multi import MultiSensorEvaluator
from sgeval.evaluators.sensor import METHODS, Evaluation, SensorEvaluator

__all__ = [
    "METHODS",
    "REGISTER",
    "BatchedSensorEvaluator",
    "CommonConstants",
    "Evaluation",
    "MultiSensorEvaluator",
    "PreviousConstants",
    "ProposedConstants",
    "PrototypeConstants",
    "SensorEvaluator",
    "apply_reading",
    "constants_for",
]
