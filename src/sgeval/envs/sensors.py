"""Sensor inputs of the environments (paper Eq. 19 and the noisy-TV signals).

Every action yields ``n_inputs`` accelerometer readings ``psi``:

* vibration cells (``s``/``m``/``l``), Eq. 19: ``psi = A * U`` with ``U ~ Uniform(-1, 1)``
  and ``A`` = 0.5 (small), 2.5 (medium), 9.5 (large).

  - ``signal="iid"`` (the default reading of ambiguity A14): a new ``U`` for each input.
  - ``signal="per_action"`` (the A14 alternative, *our construction*): one ``U`` per
    action shaping a waveform, ``psi_n = A * U * sin(2 pi n / period)``, ``n = 1..n_inputs``.

* learnable cells (``p``, noisy-TV grid): ``psi_n = A_p * sin(2 pi (t0 + n) / T)``,
  ``n = 1..n_inputs``, deterministic given the phase ``t0``.
* noisy-TV cells (``T``): ``psi = A_T * U``, a new ``U`` for each input, whatever ``signal``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sgeval._validation import check_positive
from sgeval.errors import ConfigError, describe

__all__ = [
    "DEFAULT_AMPLITUDES",
    "SIGNALS",
    "periodic_signal",
    "resolve_amplitudes",
    "vibration_signal",
]

#: Eq. 19 amplitudes, plus the noisy-TV grid's learnable (``p``) and TV (``T``) zones.
DEFAULT_AMPLITUDES: Mapping[str, float] = MappingProxyType(
    {"s": 0.5, "m": 2.5, "l": 9.5, "p": 2.5, "T": 9.5}
)
SIGNALS = ("iid", "per_action")


def resolve_amplitudes(value: Any, keys: Iterable[str]) -> dict[str, float]:
    """Merge a user ``amplitudes`` mapping over the defaults for ``keys``.

    Args:
        value: None or a mapping from zone letter to amplitude (>= 0); zones left out
            keep their default.
        keys: the zone letters the environment uses.

    Returns:
        A new dict with one amplitude per key (a plain dict, so environments pickle).

    Raises:
        ConfigError: ``value`` is not a mapping, has an unknown key, or a value that is
            not a finite real >= 0.
    """
    keys = tuple(keys)
    out = {k: DEFAULT_AMPLITUDES[k] for k in keys}
    if value is None:
        return out
    if not isinstance(value, Mapping):
        raise ConfigError(f"amplitudes must be a mapping such as {out}, got {describe(value)}")
    for key, amp in value.items():
        if key not in out:
            raise ConfigError(f"amplitudes has an unknown key {key!r}; known keys: {keys}")
        out[key] = check_positive(f"amplitudes[{key!r}]", amp, allow_zero=True)
    return out


def vibration_signal(
    rng: np.random.Generator,
    amplitude: float,
    n_inputs: int,
    *,
    signal: str = "iid",
    period: float = 25.0,
) -> NDArray[np.float64]:
    """One action's Eq. 19 sensor inputs.

    Args:
        rng: the random source.
        amplitude: ``A`` (>= 0).
        n_inputs: number of inputs.
        signal: ``"iid"`` (a new ``U`` per input) or ``"per_action"`` (one ``U`` per
            action times ``sin(2 pi n / period)``, ``n = 1..n_inputs``).
        period: the waveform period in inputs (``"per_action"`` only).

    Returns:
        Shape ``(n_inputs,)``, float64, every value in ``[-amplitude, amplitude]``.
    """
    if signal == "iid":
        return amplitude * rng.uniform(-1.0, 1.0, size=n_inputs)
    if signal == "per_action":
        u = rng.uniform(-1.0, 1.0)
        n = np.arange(1, n_inputs + 1, dtype=np.float64)
        return np.asarray(amplitude * u * np.sin(2.0 * np.pi * n / period), dtype=np.float64)
    raise ConfigError(f"signal must be one of {SIGNALS}, got {describe(signal)}")


def periodic_signal(
    amplitude: float, n_inputs: int, *, period: float, t0: float
) -> NDArray[np.float64]:
    """The learnable zone's inputs ``A_p * sin(2 pi (t0 + n) / period)``, ``n = 1..n_inputs``.

    Returns:
        Shape ``(n_inputs,)``, float64.
    """
    n = np.arange(1, n_inputs + 1, dtype=np.float64)
    return np.asarray(amplitude * np.sin(2.0 * np.pi * (t0 + n) / period), dtype=np.float64)
