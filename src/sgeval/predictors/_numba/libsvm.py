"""The exact engine: libsvm's SMO for the epsilon-SVR, operation by operation (numba).

:func:`solve` follows the SMO of libsvm as shipped in scikit-learn 1.9 (Fan, Chen &
Lin, JMLR 6, 2005: working-set selection using second-order information, "WSS 2") so
that the engine reproduces ``sklearn.svm.SVR`` bit for bit.  What that takes:

* the ``2l`` variables are ordered all ``alpha`` first, then all ``alpha*``;
* kernel values inside the solver are rounded to float32 (libsvm's ``Qfloat``
  cache) while the diagonal ``QD`` and the prediction use double;
* the squared distance in the solver is ``(|x_i|^2 + |x_j|^2) - 2 x_i.x_j`` and
  in the prediction ``|x - sv|^2`` of the difference vector, both dot products
  formed as the installed BLAS's ``ddot`` forms short vectors (fused multiply-adds,
  :func:`.numerics.dot_fma`, or plain products, :func:`.numerics.dot_plain`, by CPU:
  :mod:`sgeval.predictors.blas`), and ``exp`` is the C library's, as in libsvm;
* shrinking, gradient reconstruction (both of its loop orders), the iteration
  counter that triggers shrinking, the clipping of the two-variable update and
  the intercept rule (:mod:`.smo`) are libsvm's;
* ``gamma="scale"`` uses NumPy's pairwise summation (:func:`.window.scale_gamma`);
* ``max_iter=-1`` means no limit (scikit-learn's default for ``SVR``); with a
  limit, the solver stops without a final gradient reconstruction, as
  scikit-learn's libsvm does.

For speed the solver runs a gather-free code path while no variable has been
swapped by shrinking (the usual case for ``l <= 100``: shrinking first runs
after ``min(2l, 1000)`` iterations), and it defers libsvm's ``G_bar`` (only
read after shrinking) by logging the bound changes and replaying them, in the
same order, the first time shrinking runs.  Both give the same floating-point
operations as libsvm, in the same order.

The float32 kernel is evaluated with the vectorised :func:`.numerics.exp_fast` (within
2 ulp of the C library's ``exp``), falling back to ``math.exp`` for the few values whose
float32 rounding the difference could change (:func:`exp_row_f32`), so it equals
libsvm's bit for bit.  With time features the kernel matrix is Toeplitz, so ``n``
exponentials replace ``n^2 / 2`` when gamma changes.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from sgeval.predictors._numba.numerics import dot_form, exp_fast, float_to_bits
from sgeval.predictors._numba.smo import (
    FREE,
    LOWER,
    TAU,
    UPPER,
    clip_step,
    rho_add,
    rho_final,
    rho_start,
    status,
)
from sgeval.predictors._numba.window import (
    F_KGAMMA,
    Params,
    Scratch,
    State,
    fill_toeplitz,
    is_toeplitz,
)

__all__ = ["exp_row_f32", "fit", "kernel", "predict", "solve"]


_F32_MIN_NORMAL = 2.0**-126
_F32_ZERO_BELOW = 2.0**-151  # below this the float32 rounding of exp is 0 beyond doubt
_F32_MAX = 2.0**127
_MID_MARGIN = 1024  # double ulps; exp_fast and the C library's exp are both within 4


@njit(cache=True, error_model="numpy")
def exp_row_f32(row_d: Any, row_k: Any, m: int, gamma: float) -> None:
    """``row_k[t] = float32(exp(-gamma row_d[t]))`` for ``t < m``, with the C library's
    ``exp`` as libsvm uses it, but computed by :func:`exp_fast` in a vector loop.

    The float32 rounding of a value that is not within ``_MID_MARGIN`` double ulps
    of a float32 rounding midpoint does not change when the value moves by a few
    ulps, so it equals the rounding of the C library's result.  The rare entries
    near a midpoint (about 4e-6 of them), in float32's subnormal range or above
    its range are recomputed with ``math.exp``.
    """
    nflag = 0
    for t in range(m):
        v = exp_fast(-gamma * row_d[t])
        row_k[t] = np.float64(np.float32(v))
        low = float_to_bits(v) & 0x1FFFFFFF
        near_mid = abs(low - 0x10000000) <= _MID_MARGIN
        odd_range = ((v < _F32_MIN_NORMAL) & (v >= _F32_ZERO_BELOW)) | (v >= _F32_MAX)
        nflag += near_mid | odd_range
    if nflag == 0:
        return
    for t in range(m):
        x = -gamma * row_d[t]
        v = exp_fast(x)
        low = float_to_bits(v) & 0x1FFFFFFF
        near_mid = abs(low - 0x10000000) <= _MID_MARGIN
        odd_range = ((v < _F32_MIN_NORMAL) & (v >= _F32_ZERO_BELOW)) | (v >= _F32_MAX)
        if near_mid | odd_range:
            row_k[t] = np.float64(np.float32(math.exp(x)))


@njit(cache=True, error_model="numpy", inline="always")
def kernel(st: State, n: int, gamma: float, time_features: bool, e: Any) -> None:
    """Kernel rows for the exact engine: ``float32(exp(-gamma D))`` (libsvm's Qfloat),
    stored as float64, and the diagonal in double.  Only rows not valid for
    ``gamma`` are computed (one per input when gamma is fixed); ``e`` (>= n,) is scratch."""
    fl = st.fl
    PX = st.PX
    D = st.D
    K = st.K
    qdiag = st.qdiag
    kvalid = st.kvalid
    if fl[F_KGAMMA] != gamma:  # also true for the initial NaN
        fl[F_KGAMMA] = gamma
        if is_toeplitz(PX, n, time_features):
            exp_row_f32(D[0], e, n, gamma)  # D[0, k] = k^2 = D[s, s + k]
            fill_toeplitz(K, e, n)
        else:
            # lower triangle row by row, then mirrored (D is symmetric bit for bit)
            for s in range(n):
                exp_row_f32(D[s], K[s], s + 1, gamma)
            for s in range(n):
                for t in range(s):
                    K[t, s] = K[s, t]
        for s in range(n):
            qdiag[s] = math.exp(-gamma * D[s, s])
            kvalid[s] = 1
        return
    for s in range(n):
        if kvalid[s] == 1:
            continue
        exp_row_f32(D[s], K[s], n, gamma)
        for t in range(n):
            K[t, s] = K[s, t]
        qdiag[s] = math.exp(-gamma * D[s, s])
        kvalid[s] = 1


@njit(cache=True, error_model="numpy", inline="always")
def predict(
    st: State, sc: Scratch, q: Any, npairs: int, gamma: float, rho: float, fused: bool
) -> float:
    """libsvm's decision value at ``q``: sum over support vectors (training order) of
    ``sc.coef`` times the kernel, minus rho (``fused``: :attr:`.window.Params.dot_fused`)."""
    PX = st.PX
    coef = sc.coef
    diff = sc.v1[: PX.shape[1]]
    total = 0.0
    d = PX.shape[1]
    for c in range(npairs):
        a = coef[c]
        if math.fabs(a) > 0.0:
            for j in range(d):
                diff[j] = q[j] - PX[c, j]
            total += a * math.exp(-gamma * dot_form(diff, diff, fused))
    return total - rho


@njit(cache=True, error_model="numpy", inline="always")
def _second_choice(
    best: tuple[int, float], j: int, grad_diff: float, quad: float
) -> tuple[int, float]:
    """One candidate ``j`` (with ``grad_diff > 0``) for WSS 2's second variable:
    libsvm's objective decrease ``-grad_diff^2 / quad`` (``TAU`` for a non-positive
    ``quad``); ``best = (index, decrease)`` so far, ``(-1, inf)`` before any, becomes
    ``j``'s when its decrease is no larger."""
    obj = -(grad_diff * grad_diff) / (quad if quad > 0.0 else TAU)
    return (j, obj) if obj <= best[1] else best


@njit(cache=True, error_model="numpy")
def _select_direct(n: int, G: Any, st: Any, QD: Any, K: Any, tol: float) -> tuple[int, int]:
    """libsvm's ``select_working_set`` (WSS 2) while no variable was swapped:
    variables ``c`` (y = +1) and ``n + c`` (y = -1) both belong to pair ``c``.
    The same comparisons in the same order; the halves are scanned through views."""
    ell = 2 * n
    g_pos = G[:n]
    g_neg = G[n:ell]
    s_pos = st[:n]
    s_neg = st[n:ell]
    q_pos = QD[:n]
    q_neg = QD[n:ell]
    gmax = -np.inf
    gmax_idx = -1
    for t in range(n):
        if s_pos[t] != UPPER and -g_pos[t] >= gmax:
            gmax = -g_pos[t]
            gmax_idx = t
    for t in range(n):
        if s_neg[t] != LOWER and g_neg[t] >= gmax:
            gmax = g_neg[t]
            gmax_idx = t + n
    if gmax_idx == -1:
        return -1, -1
    i = gmax_idx
    ci = i if i < n else i - n
    qdi = QD[i]
    row = K[ci]
    gmax2 = -np.inf
    best = (-1, np.inf)
    # quad_coef = QD_i + QD_j - 2 y_i Q_ij = QD_i + QD_j - 2 K_ij in both halves (exact signs)
    for j in range(n):
        if s_pos[j] != LOWER:
            g = g_pos[j]
            grad_diff = gmax + g
            if g >= gmax2:
                gmax2 = g
            if grad_diff > 0.0:
                best = _second_choice(best, j, grad_diff, qdi + q_pos[j] - 2.0 * row[j])
    for j in range(n):
        if s_neg[j] != UPPER:
            g = g_neg[j]
            grad_diff = gmax - g
            if -g >= gmax2:
                gmax2 = -g
            if grad_diff > 0.0:
                best = _second_choice(best, j + n, grad_diff, qdi + q_neg[j] - 2.0 * row[j])
    if gmax + gmax2 < tol or best[0] == -1:
        return -1, -1
    return gmax_idx, best[0]


@njit(cache=True, error_model="numpy")
def _select_general(
    active_size: int, y: Any, G: Any, st: Any, idx: Any, QD: Any, K: Any, tol: float
) -> tuple[int, int]:
    """libsvm's ``select_working_set`` (WSS 2) on a permuted active set."""
    gmax = -np.inf
    gmax_idx = -1
    for t in range(active_size):
        if y[t] == 1:
            if st[t] != UPPER and -G[t] >= gmax:
                gmax = -G[t]
                gmax_idx = t
        elif st[t] != LOWER and G[t] >= gmax:
            gmax = G[t]
            gmax_idx = t
    if gmax_idx == -1:
        # Gmax = -inf: libsvm still scans for Gmax2 but cannot select j
        return -1, -1
    i = gmax_idx
    ii = idx[i]
    qdi = QD[i]
    gmax2 = -np.inf
    best = (-1, np.inf)
    for j in range(active_size):
        if y[j] == 1:
            if st[j] != LOWER:
                grad_diff = gmax + G[j]
                if G[j] >= gmax2:
                    gmax2 = G[j]
                if grad_diff > 0.0:
                    best = _second_choice(best, j, grad_diff, qdi + QD[j] - 2.0 * K[ii, idx[j]])
        elif st[j] != UPPER:
            grad_diff = gmax - G[j]
            if -G[j] >= gmax2:
                gmax2 = -G[j]
            if grad_diff > 0.0:
                best = _second_choice(best, j, grad_diff, qdi + QD[j] - 2.0 * K[ii, idx[j]])
    if gmax + gmax2 < tol or best[0] == -1:
        return -1, -1
    return gmax_idx, best[0]


@njit(cache=True, error_model="numpy")
def _swap(a: Any, i: int, j: int) -> None:
    tmp = a[i]
    a[i] = a[j]
    a[j] = tmp


@njit(cache=True, error_model="numpy")
def _reconstruct(
    active_size: int,
    ell: int,
    y: Any,
    G: Any,
    Gbar: Any,
    p: Any,
    st: Any,
    alpha: Any,
    idx: Any,
    K: Any,
) -> None:
    """libsvm's ``reconstruct_gradient`` (both loop orders, chosen by its own rule)."""
    if active_size == ell:
        return
    for j in range(active_size, ell):
        G[j] = Gbar[j] + p[j]
    nr_free = 0
    for j in range(active_size):
        if st[j] == FREE:
            nr_free += 1
    if nr_free * ell > 2 * active_size * (ell - active_size):
        for i in range(active_size, ell):
            ii = idx[i]
            yi = float(y[i])
            for j in range(active_size):
                if st[j] == FREE:
                    G[i] += alpha[j] * (yi * float(y[j]) * K[ii, idx[j]])
    else:
        for i in range(active_size):
            if st[i] == FREE:
                ii = idx[i]
                yi = float(y[i])
                alpha_i = alpha[i]
                for j in range(active_size, ell):
                    G[j] += alpha_i * (yi * float(y[j]) * K[ii, idx[j]])


@njit(cache=True, error_model="numpy")
def _be_shrunk(i: int, gmax1: float, gmax2: float, y: Any, G: Any, st: Any) -> bool:
    if st[i] == UPPER:
        if y[i] == 1:
            return -G[i] > gmax1
        return -G[i] > gmax2
    if st[i] == LOWER:
        if y[i] == 1:
            return G[i] > gmax2
        return G[i] > gmax1
    return False


@njit(cache=True, error_model="numpy")
def _gbar_event(
    pos: int, entering: bool, ell: int, y: Any, idx: Any, K: Any, C: float, Gbar: Any
) -> None:
    """libsvm's ``G_bar`` update when variable ``pos`` enters (or leaves) its upper bound:
    ``G_bar[k] +=`` (or ``-=``) ``C_i Q_ik`` with ``Q_ik = y_i y_k K``."""
    sc = float(y[pos]) * C
    ii = idx[pos]
    if entering:
        for k in range(ell):
            Gbar[k] += float(y[k]) * (sc * K[ii, idx[k]])
    else:
        for k in range(ell):
            Gbar[k] -= float(y[k]) * (sc * K[ii, idx[k]])


@njit(cache=True, error_model="numpy", inline="always")
def solve(state: State, sc: Scratch, pr: Params, n: int) -> tuple[float, int]:
    """Cold-start epsilon-SVR SMO, operation for operation as libsvm in scikit-learn 1.9.

    Args:
        state: the pairs: rows ``0..n-1`` of ``Py`` (targets), ``K`` (float32-rounded
            kernel values held in float64, libsvm's ``Qfloat``) and ``qdiag`` (the kernel
            diagonal in double) are read, nothing is written.
        sc: scratch of >= ``2n`` variables; on return ``sc.coef[:n]`` holds
            ``alpha_i - alpha*_i`` in training order.
        pr: ``C``, ``epsilon``, ``tol``, ``shrinking`` and ``max_iter`` (-1: no limit).
        n: number of training pairs ``l``.

    Returns:
        ``(rho, n_iter)``: the decision function is ``sum_i coef_i K(x_i, x) - rho``.
    """
    Py = state.Py
    K = state.K
    qdiag = state.qdiag
    C = pr.C
    epsilon = pr.epsilon
    tol = pr.tol
    shrinking = pr.shrinking
    max_iter = pr.max_iter
    alpha = sc.alpha
    G = sc.G
    Gbar = sc.Gbar
    p = sc.p
    QD = sc.QD
    y = sc.y
    st = sc.status  # libsvm's alpha_status
    active = sc.active
    idx = sc.idx
    events = sc.events
    coef = sc.coef
    ell = 2 * n
    for c in range(n):
        alpha[c] = 0.0
        p[c] = epsilon - Py[c]
        y[c] = 1
        idx[c] = c
        QD[c] = qdiag[c]
        alpha[c + n] = 0.0
        p[c + n] = epsilon + Py[c]
        y[c + n] = -1
        idx[c + n] = c
        QD[c + n] = qdiag[c]
    for i in range(ell):
        st[i] = status(alpha[i], C)
        active[i] = i
        G[i] = p[i]  # all alpha start at 0 (lower bound): G = p, G_bar = 0
        Gbar[i] = 0.0
    active_size = ell
    unshrink = False
    permuted = False  # some variable was swapped by shrinking
    gbar_live = False  # G_bar is kept up to date (else its updates are logged)
    n_events = 0
    max_events = events.shape[0]
    it = 0
    counter = min(ell, 1000) + 1
    while True:
        if max_iter != -1 and it >= max_iter:
            break
        counter -= 1
        if counter == 0:
            counter = min(ell, 1000)
            if shrinking:
                if not gbar_live:
                    for e in range(n_events):
                        _gbar_event(events[e] >> 1, (events[e] & 1) == 1, ell, y, idx, K, C, Gbar)
                    gbar_live = True
                # ---- libsvm's do_shrinking
                gmax1 = -np.inf
                gmax2 = -np.inf
                for t in range(active_size):
                    if y[t] == 1:
                        if st[t] != UPPER and -G[t] >= gmax1:
                            gmax1 = -G[t]
                        if st[t] != LOWER and G[t] >= gmax2:
                            gmax2 = G[t]
                    else:
                        if st[t] != UPPER and -G[t] >= gmax2:
                            gmax2 = -G[t]
                        if st[t] != LOWER and G[t] >= gmax1:
                            gmax1 = G[t]
                if (not unshrink) and gmax1 + gmax2 <= tol * 10:
                    unshrink = True
                    _reconstruct(active_size, ell, y, G, Gbar, p, st, alpha, idx, K)
                    active_size = ell
                t = 0
                while t < active_size:
                    if _be_shrunk(t, gmax1, gmax2, y, G, st):
                        active_size -= 1
                        while active_size > t:
                            if not _be_shrunk(active_size, gmax1, gmax2, y, G, st):
                                # libsvm's swap_index (C is the same for every variable)
                                for arr in (G, alpha, p, Gbar, QD):
                                    _swap(arr, t, active_size)
                                _swap(y, t, active_size)
                                _swap(st, t, active_size)
                                _swap(active, t, active_size)
                                _swap(idx, t, active_size)
                                permuted = True
                                break
                            active_size -= 1
                    t += 1
        direct = (not permuted) and active_size == ell
        if direct:
            i, j = _select_direct(n, G, st, QD, K, tol)
        else:
            i, j = _select_general(active_size, y, G, st, idx, QD, K, tol)
        if i == -1:
            _reconstruct(active_size, ell, y, G, Gbar, p, st, alpha, idx, K)
            active_size = ell
            direct = not permuted
            if direct:
                i, j = _select_direct(n, G, st, QD, K, tol)
            else:
                i, j = _select_general(active_size, y, G, st, idx, QD, K, tol)
            if i == -1:
                break
            counter = 1  # shrink at the next iteration
        it += 1
        ii = idx[i]
        jj = idx[j]
        kij = K[ii, jj]
        old_ai = alpha[i]
        old_aj = alpha[j]
        # QD_i + QD_j - 2 y_i y_j Q_ij = QD_i + QD_j - 2 K_ij for either sign pattern
        quad = QD[i] + QD[j] - 2.0 * kij
        if quad <= 0.0:
            quad = TAU
        alpha[i], alpha[j] = clip_step(old_ai, old_aj, G[i], G[j], y[i] == y[j], quad, C)
        # G[k] += Q_ik dai + Q_jk daj with Q_ik = y_i y_k K_ik (sign flips are exact)
        sdai = float(y[i]) * (alpha[i] - old_ai)
        sdaj = float(y[j]) * (alpha[j] - old_aj)
        if direct:
            row_i = K[ii]
            row_j = K[jj]
            g_pos = G[:n]  # views: zero-based loops vectorise, offset ones do not
            g_neg = G[n:ell]
            for e in range(n):
                term = row_i[e] * sdai + row_j[e] * sdaj
                g_pos[e] += term
                g_neg[e] += -term
        else:
            for k in range(active_size):
                kk = idx[k]
                term = K[ii, kk] * sdai + K[jj, kk] * sdaj
                if y[k] == 1:
                    G[k] += term
                else:
                    G[k] += -term
        ui = st[i] == UPPER
        uj = st[j] == UPPER
        st[i] = status(alpha[i], C)
        st[j] = status(alpha[j], C)
        for pos, was_upper in ((i, ui), (j, uj)):
            if was_upper != (st[pos] == UPPER):
                if gbar_live:
                    _gbar_event(pos, not was_upper, ell, y, idx, K, C, Gbar)
                elif n_events < max_events:
                    events[n_events] = 2 * pos + (0 if was_upper else 1)
                    n_events += 1
                else:
                    # log full: replay it and keep G_bar up to date from now on
                    for e in range(n_events):
                        _gbar_event(events[e] >> 1, (events[e] & 1) == 1, ell, y, idx, K, C, Gbar)
                    gbar_live = True
                    _gbar_event(pos, not was_upper, ell, y, idx, K, C, Gbar)
    rho = _rho(active_size, y, G, st)
    # alpha back in the original order (alpha first, then alpha*); p is free scratch now
    for t in range(ell):
        p[active[t]] = alpha[t]
    for c in range(n):
        coef[c] = p[c] - p[c + n]
    return rho, it


@njit(cache=True, error_model="numpy")
def _rho(active_size: int, y: Any, G: Any, st: Any) -> float:
    """libsvm's ``calculate_rho`` over the active variables, in their order."""
    acc = rho_start()
    for i in range(active_size):
        positive = y[i] == 1
        acc = rho_add(acc, G[i] if positive else -G[i], st[i], positive)
    return rho_final(acc)


@njit(cache=True, error_model="numpy", inline="always")
def fit(st: State, sc: Scratch, pr: Params, n: int, gamma: float) -> float:
    """Kernel for ``gamma`` and a cold solve on the ``n`` pairs; returns rho (the
    coefficients in ``sc.coef``)."""
    kernel(st, n, gamma, pr.time_features, sc.v1)
    rho, _ = solve(st, sc, pr, n)
    return rho
