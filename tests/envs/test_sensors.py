"""Sensor signals (paper Eq. 19, ambiguity A14, the learnable periodic signal)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sgeval.envs.sensors import (
    DEFAULT_AMPLITUDES,
    periodic_signal,
    resolve_amplitudes,
    vibration_signal,
)
from sgeval.errors import ConfigError


def test_default_amplitudes_are_eq19() -> None:
    assert dict(DEFAULT_AMPLITUDES) == {"s": 0.5, "m": 2.5, "l": 9.5, "p": 2.5, "T": 9.5}


@settings(max_examples=30, deadline=None)
@given(
    amplitude=st.floats(0.0, 20.0),
    n_inputs=st.integers(1, 300),
    seed=st.integers(0, 2**32 - 1),
)
def test_iid_shape_dtype_bounds(amplitude: float, n_inputs: int, seed: int) -> None:
    psi = vibration_signal(np.random.default_rng(seed), amplitude, n_inputs)
    assert psi.shape == (n_inputs,) and psi.dtype == np.float64
    assert np.all(np.abs(psi) <= amplitude)


def test_iid_is_uniform_times_amplitude() -> None:
    psi = vibration_signal(np.random.default_rng(0), 2.5, 20_000)
    # Uniform(-A, A): mean 0, variance A^2 / 3, range close to [-A, A].
    assert abs(psi.mean()) < 0.05
    assert psi.var() == pytest.approx(2.5**2 / 3, rel=0.03)
    assert psi.min() < -2.49 and psi.max() > 2.49
    # Same draws as the generator's uniform stream (so seeding is reproducible).
    expected = 2.5 * np.random.default_rng(0).uniform(-1.0, 1.0, size=20_000)
    np.testing.assert_array_equal(psi, expected)


def test_per_action_is_one_u_times_a_sine() -> None:
    rng = np.random.default_rng(3)
    psi = vibration_signal(rng, 9.5, 100, signal="per_action", period=25)
    u = np.random.default_rng(3).uniform(-1.0, 1.0)
    n = np.arange(1, 101)
    np.testing.assert_allclose(psi, 9.5 * u * np.sin(2 * np.pi * n / 25), rtol=0, atol=1e-12)
    assert np.all(np.abs(psi) <= 9.5)
    # The period shapes the waveform.
    other = vibration_signal(np.random.default_rng(3), 9.5, 100, signal="per_action", period=10)
    assert not np.allclose(psi, other)


def test_signal_choice_is_validated() -> None:
    with pytest.raises(ConfigError, match="signal"):
        vibration_signal(np.random.default_rng(0), 1.0, 5, signal="white")


def test_periodic_signal_known_values() -> None:
    psi = periodic_signal(2.0, 4, period=4.0, t0=0)
    np.testing.assert_allclose(psi, [2.0, 0.0, -2.0, 0.0], atol=1e-12)
    shifted = periodic_signal(2.0, 4, period=4.0, t0=1)
    np.testing.assert_allclose(shifted, [0.0, -2.0, 0.0, 2.0], atol=1e-12)
    assert psi.dtype == np.float64


def test_resolve_amplitudes() -> None:
    assert dict(resolve_amplitudes(None, "sml")) == {"s": 0.5, "m": 2.5, "l": 9.5}
    assert dict(resolve_amplitudes({"m": 3}, "sml")) == {"s": 0.5, "m": 3.0, "l": 9.5}
    out = resolve_amplitudes({"s": 0}, "sml")
    assert out["s"] == 0.0
    # A fresh dict each time: changing one result does not touch the defaults.
    out["m"] = 1.0
    assert resolve_amplitudes(None, "m") == {"m": 2.5}


@pytest.mark.parametrize(
    ("value", "pattern"),
    [
        ({"x": 1.0}, r"amplitudes has an unknown key 'x'"),
        ({"p": 1.0}, r"amplitudes has an unknown key 'p'"),
        ({"s": -1.0}, r"amplitudes\['s'\] must be >= 0"),
        ({"m": float("nan")}, r"amplitudes\['m'\] must be finite"),
        ({"l": "big"}, r"amplitudes\['l'\] must be a real number"),
        ([0.5, 2.5, 9.5], r"amplitudes must be a mapping"),
    ],
)
def test_resolve_amplitudes_errors(value: object, pattern: str) -> None:
    with pytest.raises(ConfigError, match=pattern):
        resolve_amplitudes(value, "sml")
