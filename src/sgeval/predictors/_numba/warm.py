"""The fast engine: a warm-started SMO for the epsilon-SVR, vectorised (numba).

It solves the same dual as the exact engine (:mod:`.libsvm`), with the same stopping
rule (maximal violating pair below ``tol``), but warm-started from the previous
forecast's multipliers, in double precision, and written so that LLVM vectorises every
pass over the pairs:

* working-set selection (WSS 2) is branch-free: each pass computes a candidate
  value for every pair with ``select`` instructions and reduces int64 keys that
  carry the value's order and the variable's position (:func:`.numerics.ordered_bits`),
  so one vector reduction gives the extreme and where it is.  The first pass also
  reduces the stopping rule's maximum over ``I_low``, so a converged solve ends before
  the second pass; the second maximises the objective decrease, kept positive, whose
  bits need no reordering.  The solve keeps the gradients ``G`` as one array, which the
  passes read and each step updates;
* the kernel uses a degree-7 polynomial ``exp`` (relative error below 7.5e-9,
  :func:`.numerics.exp_poly7`); when gamma changes every kernel entry is recomputed
  (the lower triangle, its exps in one flat pass, mirrored) and ``f`` is rebuilt in the
  vectorisable order ``f += K_s beta_s``.  With time features that kernel is Toeplitz:
  its ``n`` values stay in one palindromic row (``Scratch.toe``), whose slices are the
  rows of ``K`` (:func:`row_of`), and no ``n x n`` matrix is written;
* no shrinking: for ``l <= 100`` pairs a full vector pass is cheaper than the
  bookkeeping of an active set.

A key is the value's ordered bits with the low ``b`` bits replaced by the position
(``b`` bits hold the ``2l`` positions: 8 for 100 pairs), so among values equal in all
but their last ``b`` bits the first variable in libsvm's scan order wins; the variable
chosen is then within ``2^b`` ulps (a relative ``2^(b-52)``) of the extreme, where
libsvm takes the first of exactly equal values.  Near convergence the free support
vectors' gradients agree to a few ulps, so such near-ties do occur and the solver's path
can differ in its last bits from a scan's; the engine's contract is its agreement with
scikit-learn (``tests/predictors``), not a path.

The two-variable step is libsvm's (:mod:`.smo`); so is the intercept rule, computed
branch-free, its mean in four partial sums (:func:`_rho`, tested against
:func:`.smo.rho_add`).  The two
working-set passes and the intercept rule's bounds pass are compiled with
:data:`.numerics.NO_NAN` (``nnan``, ``nsz``), which changes none of their results: their
operands are never NaN (finite inputs; kernel values in ``[0, 1]``; reciprocal
curvatures at most ``1 / 2.2e-16``, since an RBF ``quad = 2 - 2 K`` is 0, which becomes
``TAU``, or at least one ulp of 2), and they compare zeros only with ``==`` (the bounds
pass may return either zero of a max or min, which the midpoint rule cannot tell
apart).  Nothing else here uses ``fastmath`` (see :mod:`.numerics` for why ``exp`` must
not).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from sgeval.predictors._numba.numerics import (
    NO_NAN,
    dot_fma,
    exp_poly7,
    exp_poly7_in_range,
    float_to_bits,
    ordered_bits,
    select,
    vmax,
    vmin,
)
from sgeval.predictors._numba.smo import TAU, clip_step
from sgeval.predictors._numba.window import (
    F_KGAMMA,
    I_FV,
    Params,
    Scratch,
    State,
    is_toeplitz,
)

__all__ = ["SNAP", "fit", "kernel", "predict", "row_of", "solve"]

SNAP = 1e-12  # relative distance to a bound that counts as the bound


# --------------------------------------------------------------------------- kernel

_KMIN = -460.0  # the least kernel argument: exp(-460) = 1.7e-200 keeps subnormals out


@njit(cache=True, inline="always")
def _kval(x: float) -> float:
    """A kernel value ``exp(x)`` for ``x = -gamma D`` (at most a rounding error above 0):
    :func:`.numerics.exp_poly7`'s bits for ``x >= -460``, and ``exp(-460)`` below, where
    the kernel is below 1.7e-200 and adds nothing to a sum of order ``epsilon``.  One
    ``max`` in place of ``exp_poly7``'s two clamps and a test that zeroed values below
    1e-200 (the measured gain: docs/performance.md)."""
    return exp_poly7_in_range(select(x > _KMIN, x, _KMIN))


@njit(cache=True, error_model="numpy")
def _axpy_rows(K: Any, toe: Any, toeplitz: bool, beta: Any, fv: Any, lo: int, n: int) -> None:
    """``fv[:n] += sum_{s >= lo} K_s beta[s]`` in the vectorisable column order, the rows
    ``K_s`` as :func:`row_of` reads them (from ``K``, or from the one row of a Toeplitz
    kernel in ``toe``: the same values in the same order)."""
    for s in range(lo, n):
        b = beta[s]
        if b != 0.0:
            row = row_of(K, toe, toeplitz, s)
            for t in range(n):
                fv[t] += row[t] * b


@njit(cache=True, inline="always")
def row_of(K: Any, toe: Any, toeplitz: bool, c: int) -> Any:
    """Row ``c`` of the kernel: ``K[c]``, or its view in ``toe`` when :func:`kernel` left
    a Toeplitz kernel there (the same values; entries from ``n`` on are not the row's)."""
    if toeplitz:
        mid = toe.shape[0] // 2
        return toe[mid - c : mid - c + K.shape[1]]
    return K[c]


@njit(cache=True, error_model="numpy")
def _lower_triangle(Dtri: Any, K: Any, buf: Any, n: int, gamma: float) -> None:
    """``K[s, t] = exp(-gamma D[s, t])`` for ``t <= s < n``, from ``Dtri``, the triangle of
    ``D`` row after row.  The exps run in one flat pass into ``buf`` (row by row, in the
    loop that needs them, the short rows' remainders and the caller's register pressure
    made each exp about 3x dearer; a first pass that scaled ``D``'s rows into ``buf``
    made the whole 9-16% dearer: docs/performance.md), then go to ``K``'s rows."""
    for k in range(n * (n + 1) // 2):
        buf[k] = _kval(-gamma * Dtri[k])
    k = 0
    for s in range(n):
        row = K[s]
        for t in range(s + 1):
            row[t] = buf[k + t]
        k += s + 1


@njit(cache=True, error_model="numpy", inline="always")
def kernel(st: State, sc: Scratch, n: int, gamma: float, time_features: bool) -> bool:
    """Bring the kernel rows and ``f = K beta`` (``beta = sc.beta``) up to date.

    When gamma changed every row is recomputed (the lower triangle, mirrored) and ``f``
    is rebuilt.  With time features that kernel is Toeplitz: its ``n`` values go to
    ``sc.toe`` instead of ``K``, whose rows are then marked not valid, and the solve
    reads its rows there (:func:`row_of`).  Otherwise only rows not yet valid are computed
    and mirrored, and ``f`` is recomputed where it is stale.

    Returns:
        Whether the rows are in ``sc.toe`` (else in ``st.K``) until the next call.
    """
    K = st.K
    D = st.D
    fv = st.fv
    beta = sc.beta
    if st.fl[F_KGAMMA] != gamma or st.ints[I_FV] == 0:
        # new kernel values everywhere (or the pairs shifted): no reciprocal row holds
        for t in range(st.rvalid.shape[0]):
            st.rvalid[t] = 0
    if st.fl[F_KGAMMA] != gamma:  # also true for the initial NaN
        st.fl[F_KGAMMA] = gamma
        for t in range(n):
            fv[t] = 0.0
        if is_toeplitz(st.PX, n, time_features):
            toe = sc.toe
            mid = toe.shape[0] // 2
            row_d = D[0]  # D[0, k] = k^2 = D[s, s + k]
            for t in range(n):
                toe[mid + t] = _kval(-gamma * row_d[t])
            for t in range(1, n):
                toe[mid - t] = toe[mid + t]
            _axpy_rows(K, toe, True, beta, fv, 0, n)
            for s in range(n):
                st.qdiag[s] = toe[mid]
                st.kvalid[s] = 0  # a later call with this gamma computes them in K
            st.ints[I_FV] = n
            return True
        else:
            # the lower triangle (half the exps), mirrored, then f row by row
            _lower_triangle(st.Dtri, K, sc.tri, n, gamma)
            for s in range(n):
                for t in range(s):
                    K[t, s] = K[s, t]
            _axpy_rows(K, sc.toe, False, beta, fv, 0, n)
        for s in range(n):
            st.qdiag[s] = K[s, s]
            st.kvalid[s] = 1
        st.ints[I_FV] = n
        return False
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
        # the new column of R: its divisions in one vector pass, then stored in every
        # row (a row not held is recomputed whole when it is needed)
        col = sc.v1
        qs = st.qdiag[s]
        for t in range(n):
            col[t] = _recip(st.qdiag[t] + qs - 2.0 * row[t])
        for t in range(n):
            st.R[t, s] = col[t]
    nvalid = st.ints[I_FV]
    if nvalid == 0:
        for t in range(n):
            fv[t] = 0.0
        _axpy_rows(K, sc.toe, False, beta, fv, 0, n)
    else:
        # pairs that entered since have alpha = alpha* = 0: only their own f is new
        for c in range(nvalid, n):
            row = K[c]
            v = 0.0
            for e2 in range(n):
                v += row[e2] * beta[e2]
            fv[c] = v
    st.ints[I_FV] = n
    return False


# --------------------------------------------------------------------------- solver


@njit(cache=True, inline="always")
def _recip(quad: float) -> float:
    """``1 / quad`` with libsvm's replacement ``TAU`` for a non-positive curvature."""
    return 1.0 / select(quad > 0.0, quad, TAU)


@njit(cache=True, error_model="numpy", inline="always")
def _recip_row(st: State, Ki: Any, ci: int, n: int) -> None:
    """Row ``ci`` of ``R`` from the kernel's row ``Ki`` (vectorised divisions, once per
    row and kernel)."""
    qdi = st.qdiag[ci]
    for c in range(n):
        st.R[ci, c] = _recip(qdi + st.qdiag[c] - 2.0 * Ki[c])
    st.rvalid[ci] = 1


_KEY_MIN = -0x8000000000000000  # below every key


@njit(cache=True, inline="always")
def _position_bits(m: int) -> int:
    """Bits that hold the positions ``0 .. m - 1`` (at least 1)."""
    b = 1
    while (1 << b) < m:
        b += 1
    return b


@njit(cache=True, inline="always")
def _variable(pos: int, n: int) -> int:
    """The variable at scan position ``pos`` (``2c``: alpha_c, ``2c + 1``: alpha*_c), as
    ``c`` or ``n + c``."""
    return (pos >> 1) + n * (pos & 1)


@njit(cache=True, error_model="numpy", fastmath=set(NO_NAN))
def _violator(
    n: int, ap: Any, an: Any, G: Any, C: float, two_eps: float, bits: int
) -> tuple[int, float]:
    """WSS 2's first variable (``c``: alpha_c, ``n + c``: alpha*_c), the maximum of
    ``-y G`` over ``I_up`` (the first of equal keys, module docstring; -1 when ``I_up``
    is empty), and the maximum of ``y G`` over ``I_low`` (``-inf`` when it is empty),
    which the stopping rule needs; ``G`` holds the gradients of the alphas.  One vector
    reduction of int64 keys and one of doubles (loads only, so the vectoriser needs no
    aliasing checks); positions count down, so the largest key is the first.

    One key per pair: where alpha*_c is in ``I_up`` its value ``2 epsilon - g`` is never
    below alpha_c's ``-g``, so the pair's candidate is alpha*_c, else alpha_c (if in
    ``I_up``).  The same choice as two keys per pair unless the two values of one pair
    share a key's bucket (``|g| > 2 epsilon 2^(52 - b)``), where alpha* is taken instead
    of the first in scan order.  Likewise ``y G`` over ``I_low`` is ``g`` where alpha_c
    is in it, which is never below alpha*_c's ``g - 2 epsilon``."""
    low = (1 << bits) - 1
    top = ~low
    kmax = _KEY_MIN
    m2 = -np.inf
    for c in range(n):
        g = G[c]  # G of alpha_c (y = +1); alpha*_c has G = 2 epsilon - g
        star = an[c] > 0.0
        v = select(star, two_eps - g, select(ap[c] < C, -g, -np.inf))
        kmax = max(kmax, (ordered_bits(v) & top) | (low - 2 * c - star))
        m2 = vmax(m2, select(ap[c] > 0.0, g, select(an[c] < C, g - two_eps, -np.inf)))
    if (kmax & top) == (ordered_bits(-np.inf) & top):
        return -1, m2
    return _variable(low - (kmax & low), n), m2


@njit(cache=True, error_model="numpy", inline="always")
def _step(n: int, G: Any, Ki: Any, Kj: Any, dbi: float, dbj: float) -> None:
    """``G += K_i dbi + K_j dbj``, the gradients after a step, from the kernel's rows
    (a pass of its own: fused with the next selection, the loop vectorises but ran at
    0.80-0.95x of the two passes; inlined, it saves a call per iteration:
    docs/performance.md)."""
    for c in range(n):
        G[c] += Ki[c] * dbi + Kj[c] * dbj


@njit(cache=True, inline="always")
def _gain(
    a: float, b: float, g: float, inv: float, gmax: float, C: float, two_eps: float
) -> tuple[float, bool]:
    """For the pair with ``alpha = a``, ``alpha* = b``, gradient ``g`` and ``inv = R[ci, c]``
    (``R = 1 / quad``): the larger of the objective decreases ``(gd^2) inv`` of alpha and
    alpha* (each ``-1`` unless in ``I_low`` with ``gd > 0``), and whether it is alpha's.

    Where both decrease the objective, alpha's is never the smaller: ``gd1 = gmax + g``
    and ``gd2 = gmax - (2 epsilon - g)`` share ``inv``, and rounding keeps ``gd1 >= gd2``
    (``2 epsilon - g >= -g`` in floating point).  So alpha wins unless it decreases
    nothing, and then alpha* is the candidate: one key per pair, with the same result as
    the larger of two keys (alpha, first in scan order, also wins their ties).  The
    decrease is kept positive, so its bits are already an int64 of the same order (no
    :func:`.numerics.ordered_bits`)."""
    gd1 = gmax + g
    gd2 = gmax - (two_eps - g)
    first = (a > 0.0) & (gd1 > 0.0)
    gd = select(first, gd1, gd2)
    valid = first | ((b < C) & (gd2 > 0.0))
    return select(valid, (gd * gd) * inv, -1.0), first


@njit(cache=True, error_model="numpy", fastmath=set(NO_NAN))
def _partner(
    n: int,
    ap: Any,
    an: Any,
    G: Any,
    R: Any,
    ci: int,
    gmax: float,
    C: float,
    two_eps: float,
    bits: int,
) -> int:
    """WSS 2's second variable (``c``: alpha_c, ``n + c``: alpha*_c), given the first
    one's pair ``ci`` and ``-y G`` value ``gmax``: the largest objective decrease, the
    first of equal keys (module docstring); -1 when no variable decreases the
    objective.

    One vector reduction (loads only) of int64 keys; positions count down, so the
    largest key is the first.  A decrease is ``>= 0`` (``-1`` where there is none), so
    valid keys are ``>= 0`` and the others negative."""
    low = (1 << bits) - 1
    top = ~low
    kmax = _KEY_MIN
    for c in range(n):
        p, first = _gain(ap[c], an[c], G[c], R[ci, c], gmax, C, two_eps)
        k = (float_to_bits(p) & top) | (low - 2 * c - 1 + first)
        kmax = max(kmax, k)
    if kmax < 0:
        return -1
    return _variable(low - (kmax & low), n)


@njit(cache=True, error_model="numpy", inline="always")
def solve(st: State, sc: Scratch, pr: Params, n: int, toeplitz: bool) -> tuple[float, int]:
    """WSS-2 SMO on the epsilon-SVR dual, started from ``st.ap``/``st.an``, with the
    kernel's rows where :func:`kernel` left them (``toeplitz``: its return value).

    The ``2l`` variables are ``alpha_c`` (y = +1) and ``alpha*_c`` (y = -1); their
    gradients are ``G_c = epsilon - y_c + f_c`` and ``2 epsilon - G_c`` with
    ``f = K (alpha - alpha*)`` in ``st.fv`` (up to date on entry, see
    :func:`kernel`).  The solve keeps ``G`` itself (in ``sc.gp``), so each pass reads
    one array where ``epsilon - y`` and ``f`` were two; ``f`` is ``G - (epsilon - y)``
    afterwards.  Stops when the maximal violating pair is below ``tol`` (or after
    ``max_iter`` iterations, -1: no limit).  Afterwards multipliers within a relative
    1e-12 of a bound are put on it, so that round-off does not make spurious free
    variables for the intercept rule.

    Returns:
        ``(rho, n_iter)``; ``ap``/``an`` hold the solution and ``sc.beta`` the
        coefficients ``alpha - alpha*``.
    """
    C = pr.C
    epsilon = pr.epsilon
    tol = pr.tol
    max_iter = pr.max_iter
    ap = st.ap
    an = st.an
    fv = st.fv
    K = st.K
    toe = sc.toe
    qdiag = st.qdiag
    beta = sc.beta
    G = sc.gp  # G of alpha_c; alpha*_c has 2 epsilon - G_c
    two_eps = 2.0 * epsilon
    for c in range(n):
        G[c] = (epsilon - st.Py[c]) + fv[c]
    bits = _position_bits(2 * n)
    i, m2 = _violator(n, ap, an, G, C, two_eps, bits)
    it = 0
    while i != -1 and (max_iter == -1 or it < max_iter):
        ci = i if i < n else i - n
        g = G[ci]
        gmax = -g if i < n else two_eps - g  # -y G of the chosen variable
        if gmax + m2 < tol:  # the maximal violating pair is below tol: converged
            break
        qdi = qdiag[ci]
        Ki = row_of(K, toe, toeplitz, ci)
        if st.rvalid[ci] == 0:
            _recip_row(st, Ki, ci, n)
        j = _partner(n, ap, an, G, st.R, ci, gmax, C, two_eps, bits)
        if j == -1:
            break
        cj = j if j < n else j - n
        it += 1
        gi = g if i < n else two_eps - g
        gj = G[cj]
        gj = gj if j < n else two_eps - gj
        old_ai = ap[ci] if i < n else an[ci]
        old_aj = ap[cj] if j < n else an[cj]
        quad = qdi + qdiag[cj] - 2.0 * Ki[cj]
        ai, aj = clip_step(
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
        _step(n, G, Ki, row_of(K, toe, toeplitz, cj), dbi, dbj)
        i, m2 = _violator(n, ap, an, G, C, two_eps, bits)
    # f, the coefficients and the test for multipliers near a bound in one pass
    lo = SNAP * C
    hi = C - SNAP * C
    near = 0
    for c in range(n):
        fv[c] = G[c] - (epsilon - st.Py[c])
        a = ap[c]
        b = an[c]
        beta[c] = a - b
        near += _near_bound(a, lo, hi, C) + _near_bound(b, lo, hi, C)
    if near > 0:  # rare
        _snap(n, ap, an, fv, K, toe, toeplitz, C)
        for c in range(n):
            beta[c] = ap[c] - an[c]
    return _rho(n, ap, an, st.Py, fv, C, epsilon), it


@njit(cache=True, inline="always")
def _near_bound(a: float, lo: float, hi: float, C: float) -> int:
    """1 where a multiplier lies within ``SNAP`` of a bound (``lo``, ``hi``) but not on it."""
    return ((a > 0.0) & (a <= lo)) | ((a >= hi) & (a < C))


@njit(cache=True, error_model="numpy")
def _snap(n: int, ap: Any, an: Any, fv: Any, K: Any, toe: Any, toeplitz: bool, C: float) -> None:
    """Put multipliers within a relative ``SNAP`` of a bound on it (``f`` follows; the
    kernel's rows as :func:`row_of` reads them).  Called only when :func:`solve`'s last
    pass found such a multiplier (``_near_bound``): snapping is rare."""
    lo = SNAP * C
    hi = C - SNAP * C
    for c in range(n):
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
                row = row_of(K, toe, toeplitz, c)
                for e in range(n):
                    fv[e] += row[e] * db


@njit(cache=True, error_model="numpy", fastmath=set(NO_NAN))
def _rho_bounds(
    n: int, ap: Any, an: Any, Py: Any, fv: Any, C: float, epsilon: float
) -> tuple[float, float, int]:
    """The bounds part of libsvm's intercept rule, branch-free (one vector pass):
    ``(ub, lb, nr_free)`` of :func:`.smo.rho_add` over the ``2l`` variables.  A max or
    min does not depend on the order, so the result is the sequential one (up to the
    sign of a zero, which ``(ub + lb) / 2`` cannot turn into a different decision)."""
    ub = np.inf
    lb = -np.inf
    nr_free = 0
    for c in range(n):
        g = epsilon - Py[c] + fv[c]  # y G of alpha_c
        h = -(epsilon + Py[c] - fv[c])  # y G of alpha*_c
        a = ap[c]
        b = an[c]
        ub = vmin(ub, vmin(select(a <= 0.0, g, np.inf), select(b >= C, h, np.inf)))
        lb = vmax(lb, vmax(select(a >= C, g, -np.inf), select(b <= 0.0, h, -np.inf)))
        nr_free += ((a > 0.0) & (a < C)) + ((b > 0.0) & (b < C))
    return ub, lb, nr_free


@njit(cache=True, error_model="numpy")
def _rho(n: int, ap: Any, an: Any, Py: Any, fv: Any, C: float, epsilon: float) -> float:
    """libsvm's intercept rule over the 2l variables: the mean of ``y G`` over the free
    variables, else the midpoint of the bounds.

    Branch-free: the free values are summed with ``+0.0`` in place of the others, in four
    interleaved partial sums, a fixed order (so the same bits on every CPU) where
    libsvm's one sequential sum is a chain of ``2n`` dependent adds: alpha and alpha* of
    the even pairs, alpha and alpha* of the odd ones, then ``(s0 + s1) + (s2 + s3)``.  The
    mean differs from libsvm's by rounding only (``tests/predictors/test_fast_rho.py``);
    no partial sum is ``-0.0`` (each starts at ``+0.0``), as libsvm's is not."""
    ub, lb, nr_free = _rho_bounds(n, ap, an, Py, fv, C, epsilon)
    if nr_free == 0:
        return (ub + lb) / 2
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    m = n - n % 2
    for c in range(0, m, 2):
        a0 = ap[c]
        b0 = an[c]
        a1 = ap[c + 1]
        b1 = an[c + 1]
        s0 += select((a0 > 0.0) & (a0 < C), epsilon - Py[c] + fv[c], 0.0)
        s1 += select((b0 > 0.0) & (b0 < C), -(epsilon + Py[c] - fv[c]), 0.0)
        s2 += select((a1 > 0.0) & (a1 < C), epsilon - Py[c + 1] + fv[c + 1], 0.0)
        s3 += select((b1 > 0.0) & (b1 < C), -(epsilon + Py[c + 1] - fv[c + 1]), 0.0)
    for c in range(m, n):
        a0 = ap[c]
        b0 = an[c]
        s0 += select((a0 > 0.0) & (a0 < C), epsilon - Py[c] + fv[c], 0.0)
        s1 += select((b0 > 0.0) & (b0 < C), -(epsilon + Py[c] - fv[c]), 0.0)
    return ((s0 + s1) + (s2 + s3)) / nr_free


# --------------------------------------------------------------------------- protocol


@njit(cache=True, error_model="numpy", inline="always")
def predict(st: State, sc: Scratch, q: Any, n: int, gamma: float, rho: float) -> float:
    """Decision value ``sum_c beta_c K(x_c, q) - rho``."""
    PX = st.PX
    beta = sc.beta
    total = 0.0
    if PX.shape[1] == 1:
        # the exps in one vectorised pass, then the sum as four interleaved partial sums:
        # a fixed order (the same bits on every CPU) without one chain of n dependent adds
        e = sc.v1
        q0 = q[0]
        for c in range(n):
            dx = q0 - PX[c, 0]
            e[c] = exp_poly7(-gamma * (dx * dx))
        t0 = 0.0
        t1 = 0.0
        t2 = 0.0
        t3 = 0.0
        m = n - n % 4
        for c in range(0, m, 4):
            t0 += beta[c] * e[c]
            t1 += beta[c + 1] * e[c + 1]
            t2 += beta[c + 2] * e[c + 2]
            t3 += beta[c + 3] * e[c + 3]
        for c in range(m, n):
            t0 += beta[c] * e[c]
        return ((t0 + t1) + (t2 + t3)) - rho
    diff = sc.v1[: PX.shape[1]]
    for c in range(n):
        a = beta[c]
        if a != 0.0:
            for j in range(PX.shape[1]):
                diff[j] = q[j] - PX[c, j]
            total += a * exp_poly7(-gamma * dot_fma(diff, diff))
    return total - rho


@njit(cache=True, error_model="numpy", inline="always")
def fit(st: State, sc: Scratch, pr: Params, n: int, gamma: float) -> float:
    """Kernel for ``gamma`` and a warm solve from ``st.ap``/``st.an``; returns rho (the
    coefficients in ``sc.beta``)."""
    beta = sc.beta
    for c in range(n):
        beta[c] = st.ap[c] - st.an[c]
    toeplitz = kernel(st, sc, n, gamma, pr.time_features)
    rho, _ = solve(st, sc, pr, n, toeplitz)
    return rho
