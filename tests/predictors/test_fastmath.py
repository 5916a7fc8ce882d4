"""The compiled engines' fast-math flags change no result.

The one flag set in use is ``numerics.NO_NAN`` (``nnan``, ``nsz``), on the fast engine's
working-set passes and the bounds pass of its intercept rule: no ``reassoc`` (it breaks
``exp_reduce``), no ``contract`` (it fuses a multiply and an add into a different
rounding) and no ``ninf`` (the reductions use infinite sentinels); and no function
with fast-math flags calls an ``exp``.
"""

from __future__ import annotations

import importlib
import pkgutil

import numpy as np
import pytest
from numba import njit
from numba.core.registry import CPUDispatcher

import sgeval.predictors._numba as numba_pkg
from sgeval.predictors import SVRPredictor
from sgeval.predictors._numba import warm
from sgeval.predictors._numba.numerics import NO_NAN
from sgeval.predictors._numba.window import F_KGAMMA, I_NP

MODULES = [
    importlib.import_module(f"{numba_pkg.__name__}.{m.name}")
    for m in pkgutil.iter_modules(numba_pkg.__path__)
] + [importlib.import_module("sgeval.evaluators._kernel")]
EXPS = {
    "exp_poly7",
    "exp_poly7_in_range",
    "exp_fast",
    "exp_reduce",
    "exp_reduce_in_range",
    "exp_poly7_array",
    "exp_fast_array",
    "_kval",
}


def _dispatchers() -> list[tuple[str, CPUDispatcher]]:
    return [
        (f"{mod.__name__}.{name}", obj)
        for mod in MODULES
        for name, obj in vars(mod).items()
        if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == mod.__name__
    ]


def _reached(disp: CPUDispatcher) -> set[str]:
    """Names of every compiled function ``disp`` calls, directly or through the
    functions it calls (an inlined helper is compiled with its caller's flags)."""
    seen: set[str] = set()
    todo = [disp]
    while todo:
        func = todo.pop().py_func
        for name in func.__code__.co_names:
            callee = func.__globals__.get(name)
            if isinstance(callee, CPUDispatcher) and name not in seen:
                seen.add(name)
                todo.append(callee)
    return seen


def test_no_nan_is_the_only_flag_set() -> None:
    assert frozenset({"nnan", "nsz"}) == NO_NAN
    flagged = {}
    for name, disp in _dispatchers():
        flags = disp.targetoptions.get("fastmath", False)
        assert flags is False or set(flags) <= NO_NAN, name
        if flags:
            flagged[name] = disp
            assert not EXPS & _reached(disp), f"{name} calls an exp"
    assert sorted(flagged) == sorted(
        f"{warm.__name__}.{n}" for n in ("_partner", "_rho_bounds", "_violator")
    )
    # the walk does reach through inlined helpers: the partner pass's objectives
    assert "_gain" in _reached(warm._partner)
    assert "exp_poly7_in_range" in _reached(warm.kernel)
    assert "exp_reduce_in_range" in _reached(warm.kernel)


@pytest.mark.parametrize("features", ["ar", "time"])
def test_flagged_passes_pick_what_the_plain_ones_pick(features: str) -> None:
    # the same two passes compiled without flags choose the same working sets
    plain = {
        n: njit(error_model="numpy")(getattr(warm, n).py_func)
        for n in ("_violator", "_partner", "_rho_bounds")
    }
    rng = np.random.default_rng(7)
    p = SVRPredictor(engine="fast", features=features, gamma="scale")
    for psi in 2.5 * rng.uniform(-1.0, 1.0, 60):
        p.update(float(psi))
    p.predict_next()  # a solved state: multipliers at both bounds and free
    st, sc = p._st, p._sc
    n = int(st.ints[I_NP])
    C, two_eps = p._pr.C, 2.0 * p._pr.epsilon
    bits = warm._position_bits(2 * n)
    # the same gamma again: every kernel row in K (a Toeplitz kernel was left in sc.toe)
    assert not warm.kernel(st, sc, n, float(st.fl[F_KGAMMA]), features == "time")
    for c in range(n):
        warm._recip_row(st, st.K[c], c, n)
    for shift in np.linspace(-0.3, 0.3, 7):  # off the optimum: violators on both sides
        fv = st.fv[:n] + shift * rng.standard_normal(n)
        G = (p._pr.epsilon - st.Py[:n]) + fv  # the gradients of the alphas
        args = (n, st.ap, st.an, G, C, two_eps, bits)
        i, m2 = warm._violator(*args)
        assert (i, m2) == plain["_violator"](*args)
        b = (n, st.ap, st.an, st.Py, fv, C, p._pr.epsilon)
        assert warm._rho_bounds(*b) == plain["_rho_bounds"](*b)
        g = G[i % n]
        gmax = -g if i < n else two_eps - g
        for ci in range(n):
            a = (n, st.ap, st.an, G, st.R, ci, gmax, C, two_eps, bits)
            assert warm._partner(*a) == plain["_partner"](*a)
