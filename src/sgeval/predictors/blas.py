"""How the installed BLAS forms a short dot product, which the exact engine must copy.

scikit-learn's libsvm forms every distance of the RBF kernel with BLAS ``ddot``
(through SciPy's BLAS).  For vectors shorter than its SIMD block (16 doubles), OpenBLAS
adds the products one after the other, but whether each product is fused into the sum
depends on the kernel OpenBLAS picks for the CPU: fused multiply-adds on the Intel
machine this engine was first matched on, plain products then additions on an AMD EPYC
(Zen 3, 2026-12-17), with the same wheels.  The exact engine forms its dot products the
way :func:`ddot_form` finds the installed ``ddot`` forms them, so that it stays bit for
bit equal to scikit-learn on either CPU.  With one feature (AR window 1, time features)
both forms are the plain product, so only windows of 2 or more are affected.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

from sgeval.predictors._numba.numerics import dot_form

__all__ = ["FORMS", "ddot_form"]

FORMS = ("fused", "plain", "other")
"""The values of :func:`ddot_form`."""


def _probe_vectors() -> list[tuple[np.ndarray, np.ndarray]]:
    """Vectors of 2 to 15 elements on which the two forms give different sums: the
    first one exactly (``1 * 1 + (1 + 2^-30)(-(1 - 2^-30))`` is ``2^-60`` fused and 0
    plain), then seeded random ones."""
    e = 2.0**-30
    cases = [(np.array([1.0, 1.0 + e]), np.array([1.0, -(1.0 - e)]))]
    rng = np.random.default_rng(20261217)
    for n in range(2, 16):
        for _ in range(8):
            cases.append((rng.standard_normal(n), rng.standard_normal(n)))
    return cases


def classify(ddot: Callable[[np.ndarray, np.ndarray], float]) -> str:
    """``"fused"`` or ``"plain"`` if ``ddot`` equals that form on every probe vector,
    else ``"other"`` (a BLAS that orders or blocks short sums differently)."""
    cases = _probe_vectors()
    got = [float(ddot(a, b)) for a, b in cases]
    for name, fused in (("fused", True), ("plain", False)):  # the engine's own two forms
        if all(g == dot_form(a, b, fused) for g, (a, b) in zip(got, cases, strict=True)):
            return name
    return "other"


@functools.cache
def ddot_form() -> str:
    """How SciPy's BLAS ``ddot`` (the one scikit-learn's libsvm calls) forms short dot
    products on this machine: ``"fused"``, ``"plain"`` or ``"other"`` (probed once per
    process)."""
    from scipy.linalg.blas import ddot

    return classify(ddot)
