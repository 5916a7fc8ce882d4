"""The fast engine's warm start, second stage: Newton steps on the free multipliers.

After a new pair enters (at ``alpha = alpha* = 0``) and the kernel changes, the
previous solution is still feasible but no longer optimal, and SMO would move one pair
per iteration to restore the KKT conditions: the intercept has moved, and with it every
free multiplier.  :func:`step` restores them for the current guess of the free set in
one linear solve instead.  The free multipliers ``F`` (signs ``s``: +1 for
``0 < alpha < C``, -1 for ``0 < alpha* < C``) and the intercept ``rho`` solve the KKT
equations of the free set with the bounded multipliers held,

    (K beta)_c - rho = y_c - s_c epsilon   (c in F),      sum(beta) = 0,

through a Cholesky factor of ``K_FF``.  The newcomer joins ``F`` on the side of its
residual when it lies outside the tube.  The step is cut back to the box (a ratio test);
a multiplier that reaches its bound leaves ``F`` and the solve repeats, at most
``ROUNDS`` times.  Every step keeps the box and the equality constraint, so SMO
(:func:`.warm.solve`) then finishes from a feasible point to the same stopping rule: the
result differs from a plain warm start only by where, within ``tol``, SMO stops.

``benchmarks/warm_start_newton.py`` measured what it saves: solver iterations per input
on the benchmark mix (``docs/performance.md``).
"""

from __future__ import annotations

import math
from typing import Any

from numba import njit

from sgeval.predictors._numba.window import Params, Scratch, State

__all__ = ["PIVOT", "ROUNDS", "step"]

ROUNDS = 3  # solves per input; one more round saved < 0.1 iteration (warm_start_newton.py)
PIVOT = 1e-10  # smallest pivot of the Cholesky factor (the kernel diagonal is 1)


@njit(cache=True, error_model="numpy")
def _factor(L: Any, m: int) -> bool:
    """Cholesky factor of the lower triangle of ``L[:m, :m]``, in place; False when a
    pivot is below ``PIVOT`` (near-duplicate pairs: the free set's kernel is singular)."""
    for j in range(m):
        d = L[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > PIVOT:  # also NaN
            return False
        d = math.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, m):
            t = L[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / d
    return True


@njit(cache=True, error_model="numpy")
def _solve(L: Any, m: int, b: Any) -> None:
    """``b[:m] <- (L L^T)^-1 b[:m]`` for the factor of :func:`_factor`."""
    for i in range(m):
        t = b[i]
        for k in range(i):
            t -= L[i, k] * b[k]
        b[i] = t / L[i, i]
    for i in range(m - 1, -1, -1):
        t = b[i]
        for k in range(i + 1, m):
            t -= L[k, i] * b[k]
        b[i] = t / L[i, i]


@njit(cache=True, error_model="numpy")
def _free_set(st: State, sc: Scratch, pr: Params, n: int) -> int:
    """Fill ``sc.free``/``sc.sign`` with the free multipliers and the newcomer; their
    count, or -1 when a pair has both multipliers positive (no free-set guess)."""
    C = pr.C
    eps = pr.epsilon
    ap = st.ap
    an = st.an
    free = sc.free
    sign = sc.sign
    m = 0
    for c in range(n):
        a = ap[c]
        b = an[c]
        if a > 0.0 and b > 0.0:
            return -1
        if 0.0 < a < C:
            free[m] = c
            sign[m] = 1.0
            m += 1
        elif 0.0 < b < C:
            free[m] = c
            sign[m] = -1.0
            m += 1
    new = n - 1
    if m == 0 or ap[new] != 0.0 or an[new] != 0.0:
        return m
    rho = 0.0  # the old intercept, as the mean over the old free set
    for k in range(m):
        c = free[k]
        rho += st.fv[c] - (st.Py[c] - sign[k] * eps)
    rho /= m
    res = st.Py[new] - (st.fv[new] - rho)
    if abs(res) > eps:
        free[m] = new
        sign[m] = 1.0 if res > 0.0 else -1.0
        m += 1
    return m


@njit(cache=True, error_model="numpy")
def step(st: State, sc: Scratch, pr: Params, n: int) -> None:
    """Newton steps on the free set of ``st.ap``/``st.an`` (``st.fv`` up to date on entry
    and on exit); nothing changes when no free set is found or its kernel is singular.

    The rounds keep ``f`` on the free set only (``m x m`` work); the whole ``f`` follows
    once, at the end, for the pairs whose coefficient moved."""
    m = _free_set(st, sc, pr, n)
    if m <= 0:
        return
    C = pr.C
    eps = pr.epsilon
    K = st.K
    fv = st.fv
    free = sc.free
    sign = sc.sign
    L = sc.L
    u = sc.nu
    v = sc.nv
    old = sc.nold
    ff = sc.nf
    touched = sc.ntouched
    m0 = m
    for i in range(m):
        ci = free[i]
        touched[i] = ci
        sc.nstart[i] = st.ap[ci] - st.an[ci]
        ff[i] = fv[ci]
    for _ in range(ROUNDS):
        for i in range(m):
            ci = free[i]
            for j in range(i + 1):
                L[i, j] = K[ci, free[j]]
        if not _factor(L, m):
            break
        total = 0.0
        for i in range(m):
            ci = free[i]
            b = st.ap[ci] - st.an[ci]
            old[i] = b
            total += b
        for i in range(m):  # u = y_F - s eps - (f_F - K_FF beta_F): the bounded part held
            ci = free[i]
            kb = 0.0
            for j in range(m):
                kb += K[ci, free[j]] * old[j]
            u[i] = st.Py[ci] - sign[i] * eps - (ff[i] - kb)
            v[i] = 1.0
        _solve(L, m, u)
        _solve(L, m, v)
        su = 0.0
        sv = 0.0
        for i in range(m):
            su += u[i]
            sv += v[i]
        rho = (total - su) / sv
        t = 1.0
        hit = -1
        for i in range(m):  # ratio test: the longest step within the box
            d = u[i] + rho * v[i] - old[i]
            lo = 0.0 if sign[i] > 0.0 else -C
            hi = C if sign[i] > 0.0 else 0.0
            lim = 2.0
            if d > 0.0:
                lim = (hi - old[i]) / d
            elif d < 0.0:
                lim = (lo - old[i]) / d
            if lim < t:
                t = lim
                hit = i
        t = max(t, 0.0)
        for i in range(m):  # the new coefficients (u holds them from here on)
            lo = 0.0 if sign[i] > 0.0 else -C
            hi = C if sign[i] > 0.0 else 0.0
            d = u[i] + rho * v[i] - old[i]
            b = old[i] + t * d
            if i == hit:
                b = hi if d > 0.0 else lo
            b = min(max(b, lo), hi)
            ci = free[i]
            if sign[i] > 0.0:
                st.ap[ci] = b
                st.an[ci] = 0.0
            else:
                st.ap[ci] = 0.0
                st.an[ci] = -b
            u[i] = b - old[i]
        for i in range(m):  # f on the free set follows
            ci = free[i]
            acc = 0.0
            for j in range(m):
                acc += K[ci, free[j]] * u[j]
            ff[i] += acc
        if hit == -1:
            break
        for i in range(hit, m - 1):  # the multiplier at its bound leaves the free set
            free[i] = free[i + 1]
            sign[i] = sign[i + 1]
            ff[i] = ff[i + 1]
        m -= 1
        if m == 0:
            break
    for i in range(m0):  # the whole f, once, for the pairs that moved
        ci = touched[i]
        db = (st.ap[ci] - st.an[ci]) - sc.nstart[i]
        if db != 0.0:
            row = K[ci]
            for c in range(n):
                fv[c] += row[c] * db
