"""Compiled fast engine of :class:`~sgeval.predictors.svr.SVRPredictor` (numba).

The ``"fast"`` engine solves the same epsilon-SVR dual as the exact engine
(:mod:`._smo`), with the same stopping rule (maximal violating pair below
``tol``), but warm-started from the previous forecast's multipliers, in double
precision, and written so that LLVM vectorises every pass over the pairs:

* working-set selection (WSS 2) is branch-free: each pass computes a candidate
  value for every variable with ``select`` instructions and reduces them with
  ``llvm.maxnum``/``llvm.minnum`` (which the loop vectoriser turns into vector
  reductions; ``fastmath`` alone does not), then a short scalar scan finds the
  index of the extreme value;
* the update of ``f = K (alpha - alpha*)`` after a step is fused with the next
  iteration's search for the maximal violator (one pass instead of two);
* the kernel uses a degree-7 polynomial ``exp`` (relative error below 7.5e-9,
  :func:`exp_poly7`); when gamma changes every kernel entry is recomputed (the
  lower triangle, mirrored; ``n`` exps with time features, whose kernel is
  Toeplitz) and ``f`` is rebuilt in the vectorisable order ``f += K_s beta_s``;
* no shrinking: for ``l <= 100`` pairs a full vector pass is cheaper than the
  bookkeeping of an active set.

Never compile :func:`exp_poly7` (or anything that inlines :func:`._smo.exp_reduce`)
with ``fastmath`` including ``reassoc``: its rounding trick ``(x + 1.5 2^52) -
1.5 2^52`` is then folded away and the result silently becomes ``2^k``.  Nothing
here uses ``fastmath``: the installed LLVM vectorises ``llvm.maxnum``/``minnum``
reductions without fast-math flags.

The state arrays are those of :mod:`._smo` (see its docstring), bundled in
:class:`FastState`; the settings in :class:`FastParams`.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numba import njit

from sgeval.predictors._smo import (
    F_FORECAST,
    F_KGAMMA,
    I_CACHED,
    I_FV,
    I_NP,
    SNAP,
    TAU,
    dot_fma,
    exp_reduce,
    fallback_mean,
    fma,
    is_toeplitz,
    push_input,
    query_point,
    scale_gamma,
)
from sgeval.predictors._smo_simd import select as _sel
from sgeval.predictors._smo_simd import vmax as _max
from sgeval.predictors._smo_simd import vmin as _min

__all__ = [
    "FastParams",
    "FastState",
    "exp_poly7",
    "exp_poly7_array",
    "forecast",
    "kernel",
    "run",
    "solve",
]


class FastState(NamedTuple):
    """The arrays of one fast-engine predictor (layout: :mod:`._smo`)."""

    hist: Any
    """(cap,) the last inputs since reset."""
    ints: Any
    """(8,) int64 counters (``I_*``)."""
    fl: Any
    """(4,) float64 (``F_*``)."""
    PX: Any
    """(ms, d) pair inputs."""
    Py: Any
    """(ms,) pair targets."""
    xsq: Any
    """(ms,) squared norms of the pair inputs."""
    D: Any
    """(ms, ms) squared distances."""
    K: Any
    """(ms, ms) kernel values (double)."""
    qdiag: Any
    """(ms,) kernel diagonal."""
    kvalid: Any
    """(ms,) int8, 1 where a kernel row is valid for ``fl[F_KGAMMA]``."""
    ap: Any
    """(ms,) warm-start ``alpha``."""
    an: Any
    """(ms,) warm-start ``alpha*``."""
    fv: Any
    """(ms,) ``f = K (alpha - alpha*)`` (``ints[I_FV]`` leading entries valid)."""
    R: Any
    """(ms, ms) ``1 / quad_ij`` (the curvature of the pair ``i, j``), row ``i`` valid where
    ``rvalid[i] == 1``: the partner search multiplies instead of dividing."""
    rvalid: Any
    """(ms,) int8, 1 where a row of ``R`` is valid for the kernel held."""
    work: Any
    """(8, 2 ms) float64 scratch."""
    wv: Any
    """(2, ms d) float64 scratch (query point, gamma rule)."""


class FastParams(NamedTuple):
    """Settings of the fast engine."""

    time_features: bool
    """Time-index features (else AR)."""
    window: int
    """AR window."""
    min_samples: int
    """Fewest pairs for which an SVR is fitted."""
    C: float
    """Box constraint."""
    epsilon: float
    """Half-width of the tube."""
    gamma: float
    """RBF width; <= 0 selects the "scale" rule."""
    tol: float
    """Stopping tolerance (maximal violating pair)."""
    max_iter: int
    """Iteration limit, -1 for none."""


# --------------------------------------------------------------------------- kernel

_TINY = 1e-200  # kernel values below this are stored as 0 (keeps subnormals out)


@njit(cache=True, inline="always")
def exp_poly7(x: float) -> float:
    """``exp(x)`` to a relative 7.5e-9 on ``[-708, 708]``: range reduction
    (:func:`._smo.exp_reduce`) and a degree-7 Taylor polynomial (remainder at most
    ``(ln2/2)^8 e^(ln2/2) / 8!``)."""
    r, scale = exp_reduce(x)
    p = 1.0 / 5040.0
    p = fma(p, r, 1.0 / 720.0)
    p = fma(p, r, 1.0 / 120.0)
    p = fma(p, r, 1.0 / 24.0)
    p = fma(p, r, 1.0 / 6.0)
    p = fma(p, r, 0.5)
    p = fma(p, r, 1.0)
    p = fma(p, r, 1.0)
    return p * scale


@njit(cache=True, error_model="numpy")
def exp_poly7_array(x: Any, out: Any) -> None:
    """``out[i] = exp_poly7(x[i])`` (vectorised)."""
    for i in range(x.shape[0]):
        out[i] = exp_poly7(x[i])


@njit(cache=True, inline="always")
def _kval(x: float) -> float:
    v = exp_poly7(x)
    return _sel(v > _TINY, v, 0.0)


@njit(cache=True, error_model="numpy")
def _axpy_rows(K: Any, beta: Any, fv: Any, lo: int, n: int) -> None:
    """``fv[:n] += sum_{s >= lo} K[s, :n] beta[s]`` in the vectorisable column order."""
    for s in range(lo, n):
        b = beta[s]
        if b != 0.0:
            row = K[s]
            for t in range(n):
                fv[t] += row[t] * b


@njit(cache=True, error_model="numpy")
def kernel(st: FastState, n: int, gamma: float, time_features: bool) -> None:
    """Bring the kernel rows and ``f = K beta`` (``beta = st.work[0]``) up to date.

    When gamma changed every row is recomputed (``n`` exps with time features,
    whose kernel is Toeplitz, else the lower triangle, mirrored) and ``f`` is
    rebuilt.  Otherwise only rows not yet valid are computed
    and mirrored, and ``f`` is recomputed where it is stale.
    """
    K = st.K
    D = st.D
    fv = st.fv
    beta = st.work[0]
    if st.fl[F_KGAMMA] != gamma or st.ints[I_FV] == 0:
        # new kernel values everywhere (or the pairs shifted): no reciprocal row holds
        for t in range(st.rvalid.shape[0]):
            st.rvalid[t] = 0
    if st.fl[F_KGAMMA] != gamma:  # also true for the initial NaN
        st.fl[F_KGAMMA] = gamma
        for t in range(n):
            fv[t] = 0.0
        if is_toeplitz(st.PX, n, time_features):
            e = st.work[1]
            row_d = D[0]  # D[0, k] = k^2 = D[s, s + k]
            for t in range(n):
                e[t] = _kval(-gamma * row_d[t])
            for s in range(n):
                row = K[s]
                for t in range(s):
                    row[t] = e[s - t]
                for t in range(s, n):
                    row[t] = e[t - s]
            _axpy_rows(K, beta, fv, 0, n)
        else:
            # the lower triangle (half the exps), mirrored, then f row by row
            for s in range(n):
                row_d = D[s]
                row = K[s]
                for t in range(s + 1):
                    row[t] = _kval(-gamma * row_d[t])
            for s in range(n):
                for t in range(s):
                    K[t, s] = K[s, t]
            _axpy_rows(K, beta, fv, 0, n)
        for s in range(n):
            st.qdiag[s] = K[s, s]
            st.kvalid[s] = 1
        st.ints[I_FV] = n
        return
    for s in range(n):
        if st.kvalid[s] == 1:
            continue
        row_d = D[s]
        row = K[s]
        for t in range(n):
            row[t] = _kval(-gamma * row_d[t])
        for t in range(n):
            K[t, s] = row[t]
        st.qdiag[s] = K[s, s]
        st.kvalid[s] = 1
        st.rvalid[s] = 0
        for t in range(n):  # the new column of the reciprocal rows held
            if st.rvalid[t] == 1:
                st.R[t, s] = _recip(st.qdiag[t] + st.qdiag[s] - 2.0 * K[t, s])
    nvalid = st.ints[I_FV]
    if nvalid == 0:
        for t in range(n):
            fv[t] = 0.0
        _axpy_rows(K, beta, fv, 0, n)
    else:
        # pairs that entered since have alpha = alpha* = 0: only their own f is new
        for c in range(nvalid, n):
            row = K[c]
            v = 0.0
            for e2 in range(n):
                v += row[e2] * beta[e2]
            fv[c] = v
    st.ints[I_FV] = n


# --------------------------------------------------------------------------- solver


@njit(cache=True, inline="always")
def _recip(quad: float) -> float:
    """``1 / quad`` with libsvm's replacement ``TAU`` for a non-positive curvature."""
    return 1.0 / _sel(quad > 0.0, quad, TAU)


@njit(cache=True, error_model="numpy")
def _recip_row(st: FastState, ci: int, n: int) -> None:
    """Row ``ci`` of ``R`` (vectorised divisions, once per row and kernel)."""
    qdi = st.qdiag[ci]
    for c in range(n):
        st.R[ci, c] = _recip(qdi + st.qdiag[c] - 2.0 * st.K[ci, c])
    st.rvalid[ci] = 1


@njit(cache=True, error_model="numpy")
def _violators(n: int, ap: Any, an: Any, gp: Any, fv: Any, C: float, two_eps: float) -> float:
    """Maximum of ``-y G`` over the variables in ``I_up`` (a vector reduction of loads
    only, so the vectoriser needs no aliasing checks)."""
    m = -np.inf
    for c in range(n):
        g = gp[c] + fv[c]  # G of alpha_c (y = +1); alpha*_c has G = 2 epsilon - g
        m = _max(m, _max(_sel(ap[c] < C, -g, -np.inf), _sel(an[c] > 0.0, two_eps - g, -np.inf)))
    return m


@njit(cache=True, error_model="numpy")
def _find_violator(
    n: int, ap: Any, an: Any, gp: Any, fv: Any, C: float, two_eps: float, v: float
) -> int:
    """The first variable (``c``: alpha_c, ``n + c``: alpha*_c) in ``I_up`` whose
    ``-y G`` is ``v``, by the arithmetic of :func:`_violators`."""
    for c in range(n):
        g = gp[c] + fv[c]
        if ap[c] < C and -g == v:
            return c
        if an[c] > 0.0 and two_eps - g == v:
            return c + n
    return -1


@njit(cache=True, error_model="numpy")
def _step(n: int, fv: Any, K: Any, ci: int, cj: int, dbi: float, dbj: float) -> None:
    """``f += K_i dbi + K_j dbj`` (a separate pass: fused with the reduction of
    :func:`_violators`, LLVM's cost model refuses to vectorise the loop)."""
    for c in range(n):
        fv[c] += K[ci, c] * dbi + K[cj, c] * dbj


@njit(cache=True, inline="always")
def _objectives(
    c: int,
    ap: Any,
    an: Any,
    gp: Any,
    fv: Any,
    R: Any,
    ci: int,
    gmax: float,
    C: float,
    two_eps: float,
) -> tuple[float, float, float, float]:
    """For pair ``c``: the objective decreases ``-(gd^2) R[ci, c]`` (``R = 1 / quad``)
    of alpha_c and alpha*_c
    (``+inf`` unless in ``I_low`` with ``gd > 0``) and their ``y G`` (``-inf`` unless
    in ``I_low``)."""
    inv = R[ci, c]  # one reciprocal for both variables
    g = gp[c] + fv[c]
    h = two_eps - g
    low_p = ap[c] > 0.0
    low_n = an[c] < C
    gd1 = gmax + g
    gd2 = gmax - h
    o1 = _sel(low_p & (gd1 > 0.0), -(gd1 * gd1) * inv, np.inf)
    o2 = _sel(low_n & (gd2 > 0.0), -(gd2 * gd2) * inv, np.inf)
    return o1, o2, _sel(low_p, g, -np.inf), _sel(low_n, -h, -np.inf)


@njit(cache=True, error_model="numpy")
def _partners(
    n: int,
    ap: Any,
    an: Any,
    gp: Any,
    fv: Any,
    R: Any,
    ci: int,
    gmax: float,
    C: float,
    two_eps: float,
) -> tuple[float, float]:
    """WSS 2's second variable: the maximum of ``y G`` over ``I_low`` and the smallest
    objective decrease (loads only: a store would keep LLVM from vectorising)."""
    m2 = -np.inf
    omin = np.inf
    for c in range(n):
        o1, o2, y1, y2 = _objectives(c, ap, an, gp, fv, R, ci, gmax, C, two_eps)
        m2 = _max(m2, _max(y1, y2))
        omin = _min(omin, _min(o1, o2))
    return m2, omin


@njit(cache=True, error_model="numpy")
def _find_partner(
    n: int,
    ap: Any,
    an: Any,
    gp: Any,
    fv: Any,
    R: Any,
    ci: int,
    gmax: float,
    C: float,
    two_eps: float,
    v: float,
) -> int:
    """The first variable whose objective (as :func:`_partners` computes it) is ``v``."""
    for c in range(n):
        o1, o2, _, _ = _objectives(c, ap, an, gp, fv, R, ci, gmax, C, two_eps)
        if o1 == v:
            return c
        if o2 == v:
            return c + n
    return -1


@njit(cache=True, error_model="numpy")
def _update_pair(
    ai: float, aj: float, gi: float, gj: float, same: bool, quad: float, C: float
) -> tuple[float, float]:
    """libsvm's two-variable step, clipped to the box (``same``: y_i == y_j)."""
    if not same:
        delta = (-gi - gj) / quad
        diff = ai - aj
        ai += delta
        aj += delta
        if diff > 0.0:
            if aj < 0.0:
                aj = 0.0
                ai = diff
        elif ai < 0.0:
            ai = 0.0
            aj = -diff
        if diff > 0.0:
            if ai > C:
                ai = C
                aj = C - diff
        elif aj > C:
            aj = C
            ai = C + diff
        return ai, aj
    delta = (gi - gj) / quad
    total = ai + aj
    ai -= delta
    aj += delta
    if total > C:
        if ai > C:
            ai = C
            aj = total - C
    elif aj < 0.0:
        aj = 0.0
        ai = total
    if total > C:
        if aj > C:
            aj = C
            ai = total - C
    elif ai < 0.0:
        ai = 0.0
        aj = total
    return ai, aj


@njit(cache=True, error_model="numpy")
def solve(
    st: FastState, n: int, C: float, epsilon: float, tol: float, max_iter: int
) -> tuple[float, int]:
    """WSS-2 SMO on the epsilon-SVR dual, started from ``st.ap``/``st.an``.

    The ``2l`` variables are ``alpha_c`` (y = +1) and ``alpha*_c`` (y = -1); their
    gradients are ``epsilon - y_c + f_c`` and ``epsilon + y_c - f_c`` with
    ``f = K (alpha - alpha*)`` in ``st.fv`` (up to date on entry, see
    :func:`kernel`).  Stops when the maximal violating pair is below ``tol`` (or
    after ``max_iter`` iterations, -1: no limit).  Afterwards multipliers within a
    relative 1e-12 of a bound are put on it, so that round-off does not make
    spurious free variables for the intercept rule.

    Returns:
        ``(rho, n_iter)``; ``ap``/``an`` hold the solution and ``st.work[0]`` the
        coefficients ``alpha - alpha*``.
    """
    ap = st.ap
    an = st.an
    fv = st.fv
    K = st.K
    qdiag = st.qdiag
    beta = st.work[0]
    gp = st.work[1]  # epsilon - y_c: G of alpha_c is gp + f
    two_eps = 2.0 * epsilon
    for c in range(n):
        gp[c] = epsilon - st.Py[c]
    gmax = _violators(n, ap, an, gp, fv, C, two_eps)
    it = 0
    while gmax > -np.inf and (max_iter == -1 or it < max_iter):
        i = _find_violator(n, ap, an, gp, fv, C, two_eps, gmax)
        if i == -1:  # cannot happen (the scan repeats the reduction's arithmetic); a guard
            break
        ci = i if i < n else i - n
        qdi = qdiag[ci]
        if st.rvalid[ci] == 0:
            _recip_row(st, ci, n)
        gmax2, omin = _partners(n, ap, an, gp, fv, st.R, ci, gmax, C, two_eps)
        if gmax + gmax2 < tol or omin == np.inf:
            break
        j = _find_partner(n, ap, an, gp, fv, st.R, ci, gmax, C, two_eps, omin)
        if j == -1:  # as above
            break
        cj = j if j < n else j - n
        it += 1
        gi = gp[ci] + fv[ci]
        gi = gi if i < n else two_eps - gi
        gj = gp[cj] + fv[cj]
        gj = gj if j < n else two_eps - gj
        old_ai = ap[ci] if i < n else an[ci]
        old_aj = ap[cj] if j < n else an[cj]
        quad = qdi + qdiag[cj] - 2.0 * K[ci, cj]
        ai, aj = _update_pair(
            old_ai, old_aj, gi, gj, (i < n) == (j < n), quad if quad > 0.0 else TAU, C
        )
        if i < n:
            ap[ci] = ai
        else:
            an[ci] = ai
        if j < n:
            ap[cj] = aj
        else:
            an[cj] = aj
        dbi = (ai - old_ai) if i < n else (old_ai - ai)
        dbj = (aj - old_aj) if j < n else (old_aj - aj)
        _step(n, fv, K, ci, cj, dbi, dbj)
        gmax = _violators(n, ap, an, gp, fv, C, two_eps)
    _snap(n, ap, an, fv, K, C)
    for c in range(n):
        beta[c] = ap[c] - an[c]
    return _rho(n, ap, an, st.Py, fv, C, epsilon), it


@njit(cache=True, error_model="numpy")
def _snap(n: int, ap: Any, an: Any, fv: Any, K: Any, C: float) -> None:
    """Put multipliers within a relative ``SNAP`` of a bound on it (``f`` follows)."""
    lo = SNAP * C
    hi = C - SNAP * C
    near = 0
    for c in range(n):  # branch-free test first: snapping is rare
        a = ap[c]
        b = an[c]
        near += ((a > 0.0) & (a <= lo)) | ((a >= hi) & (a < C))
        near += ((b > 0.0) & (b <= lo)) | ((b >= hi) & (b < C))
    for c in range(n if near > 0 else 0):
        for sign in (1.0, -1.0):
            a = ap[c] if sign > 0.0 else an[c]
            b = a
            if 0.0 < a <= lo:
                b = 0.0
            elif hi <= a < C:
                b = C
            if b != a:
                if sign > 0.0:
                    ap[c] = b
                else:
                    an[c] = b
                db = sign * (b - a)
                row = K[c]
                for e in range(n):
                    fv[e] += row[e] * db


@njit(cache=True, error_model="numpy")
def _rho(n: int, ap: Any, an: Any, Py: Any, fv: Any, C: float, epsilon: float) -> float:
    """libsvm's intercept rule over the 2l variables (alpha first, then alpha*)."""
    nr_free = 0
    ub = np.inf
    lb = -np.inf
    sum_free = 0.0
    for c in range(n):
        a = ap[c]
        yg = epsilon - Py[c] + fv[c]  # y = +1
        if a >= C:
            lb = max(lb, yg)
        elif a <= 0.0:
            ub = min(ub, yg)
        else:
            nr_free += 1
            sum_free += yg
    for c in range(n):
        a = an[c]
        yg = -(epsilon + Py[c] - fv[c])  # y = -1
        if a >= C:
            ub = min(ub, yg)
        elif a <= 0.0:
            lb = max(lb, yg)
        else:
            nr_free += 1
            sum_free += yg
    if nr_free > 0:
        return sum_free / nr_free
    return (ub + lb) / 2


# --------------------------------------------------------------------------- protocol


@njit(cache=True, error_model="numpy")
def _predict(st: FastState, q: Any, n: int, gamma: float, rho: float, diff: Any) -> float:
    """Decision value ``sum_c beta_c K(x_c, q) - rho``."""
    PX = st.PX
    beta = st.work[0]
    total = 0.0
    if PX.shape[1] == 1:
        q0 = q[0]
        for c in range(n):
            dx = q0 - PX[c, 0]
            total += beta[c] * exp_poly7(-gamma * (dx * dx))
        return total - rho
    for c in range(n):
        a = beta[c]
        if a != 0.0:
            for j in range(PX.shape[1]):
                diff[j] = q[j] - PX[c, j]
            total += a * exp_poly7(-gamma * dot_fma(diff, diff))
    return total - rho


@njit(cache=True, error_model="numpy")
def forecast(st: FastState, pr: FastParams) -> float:
    """Forecast of the next input by the warm-started solver (cached per state)."""
    if st.ints[I_CACHED] == 1:
        return st.fl[F_FORECAST]
    n = st.ints[I_NP]
    if n < pr.min_samples:
        f = fallback_mean(st.hist, st.ints)
    else:
        d = st.PX.shape[1]
        g = pr.gamma if pr.gamma > 0.0 else scale_gamma(st.PX, n, st.wv[0], st.wv[1])
        beta = st.work[0]
        for c in range(n):
            beta[c] = st.ap[c] - st.an[c]
        kernel(st, n, g, pr.time_features)
        rho, _ = solve(st, n, pr.C, pr.epsilon, pr.tol, pr.max_iter)
        q = st.wv[0][:d]
        query_point(st.hist, st.ints, q, pr.time_features)
        f = _predict(st, q, n, g, rho, st.wv[1][:d])
    st.fl[F_FORECAST] = f
    st.ints[I_CACHED] = 1
    return f


@njit(cache=True, error_model="numpy")
def push(st: FastState, pr: FastParams, psi: float) -> None:
    """Learn one input (:func:`._smo.push_input` on the fast engine's arrays)."""
    push_input(
        psi,
        st.hist,
        st.ints,
        st.PX,
        st.Py,
        st.xsq,
        st.D,
        st.K,
        st.qdiag,
        st.kvalid,
        st.ap,
        st.an,
        pr.time_features,
        pr.window,
    )


@njit(cache=True, error_model="numpy", nogil=True)
def run(psis: Any, out: Any, st: FastState, pr: FastParams) -> None:
    """``out[j] = forecast; push(psis[j])`` for every input, in one compiled loop."""
    for j in range(psis.shape[0]):
        out[j] = forecast(st, pr)
        push(st, pr, psis[j])
