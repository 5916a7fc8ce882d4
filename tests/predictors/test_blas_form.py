"""The probe of how the installed BLAS forms short dot products (``predictors.blas``)."""

from __future__ import annotations

import numpy as np
import pytest

from sgeval.predictors import SVRPredictor
from sgeval.predictors._numba import numerics
from sgeval.predictors.blas import FORMS, classify, ddot_form


def fused(a: np.ndarray, b: np.ndarray) -> float:
    return float(numerics.dot_fma(np.ascontiguousarray(a), np.ascontiguousarray(b)))


def plain(a: np.ndarray, b: np.ndarray) -> float:
    return float(numerics.dot_plain(np.ascontiguousarray(a), np.ascontiguousarray(b), a.size))


@pytest.mark.parametrize(
    ("ddot", "expected"),
    [
        (fused, "fused"),
        (plain, "plain"),
        (lambda a, b: plain(a[::-1], b[::-1]), "other"),  # the same products, reversed
        (lambda a, b: float(np.sum(a * b, dtype=np.float64)), "other"),  # pairwise
    ],
)
def test_classify_names_the_form(ddot: object, expected: str) -> None:
    assert classify(ddot) == expected  # type: ignore[arg-type]


def test_the_first_probe_tells_the_forms_apart() -> None:
    e = 2.0**-30
    a, b = np.array([1.0, 1.0 + e]), np.array([1.0, -(1.0 - e)])
    assert fused(a, b) == 2.0**-60
    assert plain(a, b) == 0.0


def test_the_installed_form_is_known_and_drives_the_exact_engine() -> None:
    form = ddot_form()
    assert form in FORMS
    assert SVRPredictor(engine="exact", window=3)._pr.dot_fused == (form == "fused")
    # the fast engine fuses everywhere: the same results on every CPU
    assert SVRPredictor(engine="fast", window=3)._pr.dot_fused
