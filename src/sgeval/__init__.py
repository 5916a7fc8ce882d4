"""sgeval: Self-Generating Evaluation (SGE) with curiosity and fear.

Importing the package registers the Gymnasium environments
(``sgeval/VibrationCorridor-v0``, ``sgeval/VibrationGrid-v0``, ``sgeval/NoisyTVGrid-v0``).
"""

# First: importing it installs the numba cache locator, which has to be in place before
# any compiled function is decorated (sgeval._numba_cache).
from sgeval import _numba_cache  # noqa: F401
from sgeval.errors import ConfigError, InputError, LifecycleError, PredictorError, SGEvalError
from sgeval.evaluators import (
    REGISTER,
    Evaluation,
    MultiSensorEvaluator,
    PreviousConstants,
    ProposedConstants,
    PrototypeConstants,
    SensorEvaluator,
    apply_reading,
)

try:  # the environments are optional at import time while they are being built
    from sgeval import envs as envs
except ImportError:  # pragma: no cover
    envs = None  # type: ignore[assignment]

__version__ = "0.1.0"

__all__ = [
    "REGISTER",
    "ConfigError",
    "Evaluation",
    "InputError",
    "LifecycleError",
    "MultiSensorEvaluator",
    "PredictorError",
    "PreviousConstants",
    "ProposedConstants",
    "PrototypeConstants",
    "SGEvalError",
    "SensorEvaluator",
    "__version__",
    "apply_reading",
]
