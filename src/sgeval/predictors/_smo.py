"""Compiled kernels of :class:`~sgeval.predictors.svr.SVRPredictor` (numba).

Two solvers of the epsilon-SVR dual with an RBF kernel live here.

:func:`libsvm_solve` (engine ``"exact"``) follows the SMO of libsvm as shipped
in scikit-learn 1.9 (Fan, Chen & Lin, JMLR 6, 2005: working-set selection
using second-order information, "WSS 2") operation by operation, so that it
reproduces ``sklearn.svm.SVR`` to floating-point noise.  What that takes:

* the ``2l`` variables are ordered all ``alpha`` first, then all ``alpha*``;
* kernel values inside the solver are rounded to float32 (libsvm's ``Qfloat``
  cache) while the diagonal ``QD`` and the prediction use double;
* the squared distance in the solver is ``(|x_i|^2 + |x_j|^2) - 2 x_i.x_j`` and
  in the prediction ``|x - sv|^2`` of the difference vector, both dot products
  formed as OpenBLAS's ``ddot`` forms short vectors (see :func:`dot_fma`), and
  ``exp`` is the C library's, as in libsvm;
* shrinking, gradient reconstruction (both of its loop orders), the iteration
  counter that triggers shrinking, the clipping of the two-variable update and
  the intercept rule (mean of ``y_i G_i`` over free variables, else the
  midpoint of the bounds) are libsvm's;
* ``gamma="scale"`` uses NumPy's pairwise summation (:func:`np_sum`), which
  reproduces ``X.var()`` bit for bit;
* ``max_iter=-1`` means no limit (scikit-learn's default for ``SVR``); with a
  limit, the solver stops without a final gradient reconstruction, as
  scikit-learn's libsvm does.

For speed the solver runs a gather-free code path while no variable has been
swapped by shrinking (the usual case for ``l <= 100``: shrinking first runs
after ``min(2l, 1000)`` iterations), and it defers libsvm's ``G_bar`` (only
read after shrinking) by logging the bound changes and replaying them, in the
same order, the first time shrinking runs.  Both give the same floating-point
operations as libsvm, in the same order.

The ``"fast"`` engine lives in :mod:`._smo_fast` and shares the state layout
and the helpers here.  With time features the kernel matrix is Toeplitz, so both
engines evaluate ``n`` exponentials instead of ``n^2 / 2`` when gamma changes.
The exact engine evaluates its float32 kernel with the vectorised
:func:`exp_fast` (within 1 ulp of the C library's ``exp``) and falls back to
``math.exp`` for the few values whose float32 rounding the difference could
change (:func:`_exp_row_f32`), so its kernel equals libsvm's bit for bit.

State shared with :mod:`sgeval.predictors.svr` (one predictor's state is a few
preallocated arrays, so the per-input loop never touches Python objects):

* ``hist`` (cap,): the last inputs since reset, oldest first;
* ``ints`` (8,) int64 and ``fl`` (4,) float64: see the ``I_*`` and ``F_*`` constants;
* the training pairs, oldest first: ``PX`` (ms, d) inputs, ``Py`` (ms,)
  targets, ``xsq`` (ms,) squared norms, ``D`` (ms, ms) squared distances, ``K``
  (ms, ms) kernel values, ``qdiag`` (ms,) the kernel diagonal in double,
  ``kvalid`` (ms,) int8: 1 where a kernel row is valid for ``fl[F_KGAMMA]``;
  ``ap``, ``an`` (ms,): the fast engine's warm-start ``alpha`` and ``alpha*``,
  ``fv`` (ms,): its ``f = K (alpha - alpha*)`` (``ints[I_FV]`` entries valid).
  When ``max_samples`` pairs are held, a new pair shifts them all by one.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = [
    "F_FORECAST",
    "F_KGAMMA",
    "I_CACHED",
    "I_FV",
    "I_HLEN",
    "I_N",
    "I_NP",
    "SNAP",
    "TAU",
    "dot_fma",
    "exp_fast",
    "exp_fast_array",
    "exp_reduce",
    "fallback_mean",
    "fma",
    "forecast_exact",
    "is_toeplitz",
    "libsvm_solve",
    "np_mean",
    "np_sum",
    "np_var",
    "push_input",
    "query_point",
    "run_exact",
    "scale_gamma",
]

I_N = 0  # inputs seen since reset
I_HLEN = 1  # valid entries of hist
I_NP = 2  # training pairs held
I_CACHED = 3  # 1 when fl[F_FORECAST] holds the forecast for the current state
I_FV = 4  # fast engine: leading pairs whose f = K (alpha - alpha*) in fv is up to date

F_KGAMMA = 0  # gamma for which the valid kernel rows were computed (NaN: none)
F_FORECAST = 1  # cached forecast

TAU = 1e-12  # libsvm's replacement for a non-positive curvature
LOWER = 0
UPPER = 1
FREE = 2
SNAP = 1e-12  # fast engine: relative distance to a bound that counts as the bound


# --------------------------------------------------------------------------- arithmetic


@intrinsic
def _fma_intrinsic(typingctx: Any, a: Any, b: Any, c: Any) -> Any:
    """``a * b + c`` with one rounding (LLVM's ``llvm.fma.f64``, exact on any CPU)."""
    if not all(isinstance(t, types.Float) for t in (a, b, c)):
        return None
    sig = types.float64(a, b, c)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        dbl = ir.DoubleType()
        fnty = ir.FunctionType(dbl, [dbl, dbl, dbl])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.fma.f64")
        vals = [
            context.cast(builder, v, t, types.float64)
            for v, t in zip(args, signature.args, strict=True)
        ]
        return builder.call(fn, vals)

    return sig, codegen


@intrinsic
def _bits_to_float_intrinsic(typingctx: Any, v: Any) -> Any:
    """Reinterpret the bits of an int64 as a float64."""
    if not isinstance(v, types.Integer):
        return None
    sig = types.float64(v)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        val = context.cast(builder, args[0], signature.args[0], types.int64)
        return builder.bitcast(val, ir.DoubleType())

    return sig, codegen


@intrinsic
def _float_to_bits_intrinsic(typingctx: Any, v: Any) -> Any:
    """Reinterpret the bits of a float64 as an int64."""
    if not isinstance(v, types.Float):
        return None
    sig = types.int64(v)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        val = context.cast(builder, args[0], signature.args[0], types.float64)
        return builder.bitcast(val, ir.IntType(64))

    return sig, codegen


@njit(cache=True, inline="always")
def fma(a: float, b: float, c: float) -> float:
    """``a * b + c`` with one rounding."""
    return _fma_intrinsic(a, b, c)  # type: ignore[call-arg]


@njit(cache=True, inline="always")
def _bits_to_float(v: int) -> float:
    """The float64 whose bits are the int64 ``v``."""
    return _bits_to_float_intrinsic(v)  # type: ignore[call-arg]


@njit(cache=True, inline="always")
def _float_to_bits(v: float) -> int:
    """The bits of the float64 ``v`` as an int64."""
    return _float_to_bits_intrinsic(v)  # type: ignore[call-arg]


@njit(cache=True, error_model="numpy")
def dot_fma(a: Any, b: Any) -> float:
    """Dot product of two short vectors as OpenBLAS ``ddot`` forms it on x86-64.

    OpenBLAS adds the elements that do not fill a SIMD block (all of them for
    fewer than 16) with ``dot += y[i] * x[i]`` compiled to a fused multiply-add.
    For one element this is the plain product.  Windows of 16 or more may differ
    from OpenBLAS in the last bit (noise-level).
    """
    s = 0.0
    for i in range(a.shape[0]):
        s = fma(a[i], b[i], s)
    return s


_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_ROUND_SHIFT = 6755399441055744.0  # 1.5 * 2**52
_ROUND_SHIFT_BITS = 0x4338000000000000  # its bit pattern


@njit(cache=True, inline="always")
def exp_reduce(x: float) -> tuple[float, float]:
    """``x = k ln2 + r`` with ``|r| <= ln2 / 2``; returns ``(r, 2^k)``.  ``x`` is clamped
    to ``[-708, 708]``; ``k`` is rounded by adding 1.5 * 2^52, and ``2^k`` is built
    from its bits, so no float-to-int conversion blocks vectorisation.  Never compile it
    (or a caller that inlines it) with ``fastmath`` including ``reassoc``: LLVM then
    folds ``(x + 1.5 2^52) - 1.5 2^52`` to ``x`` and the result silently becomes 2^k."""
    x = -708.0 if x < -708.0 else x
    x = 708.0 if x > 708.0 else x
    shifted = x * _LOG2E + _ROUND_SHIFT
    kf = shifted - _ROUND_SHIFT
    r = fma(-kf, _LN2_LO, fma(-kf, _LN2_HI, x))
    k = _float_to_bits(shifted) - _ROUND_SHIFT_BITS
    return r, _bits_to_float((k + 1023) << 52)


@njit(cache=True, inline="always")
def exp_fast(x: float) -> float:
    """``exp(x)`` without a library call, so loops of it vectorise.

    Range reduction (:func:`exp_reduce`) and a degree-13 Taylor polynomial in
    Horner form with fused multiply-adds; relative error about 2e-16 (within
    2 ulp of the C library) on ``[-708, 708]``.
    """
    r, scale = exp_reduce(x)
    p = 1.0 / 6227020800.0
    p = fma(p, r, 1.0 / 479001600.0)
    p = fma(p, r, 1.0 / 39916800.0)
    p = fma(p, r, 1.0 / 3628800.0)
    p = fma(p, r, 1.0 / 362880.0)
    p = fma(p, r, 1.0 / 40320.0)
    p = fma(p, r, 1.0 / 5040.0)
    p = fma(p, r, 1.0 / 720.0)
    p = fma(p, r, 1.0 / 120.0)
    p = fma(p, r, 1.0 / 24.0)
    p = fma(p, r, 1.0 / 6.0)
    p = fma(p, r, 0.5)
    p = fma(p, r, 1.0)
    p = fma(p, r, 1.0)
    return p * scale


@njit(cache=True, error_model="numpy")
def exp_fast_array(x: Any, out: Any) -> None:
    """``out[i] = exp_fast(x[i])`` (vectorised)."""
    for i in range(x.shape[0]):
        out[i] = exp_fast(x[i])


@njit(cache=True, error_model="numpy")
def _pairwise_block(a: Any, lo: int, n: int) -> float:
    """NumPy's pairwise-sum leaf (n <= 128): 8 interleaved partial sums."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0 = a[lo]
    r1 = a[lo + 1]
    r2 = a[lo + 2]
    r3 = a[lo + 3]
    r4 = a[lo + 4]
    r5 = a[lo + 5]
    r6 = a[lo + 6]
    r7 = a[lo + 7]
    i = 8
    stop = n - (n % 8)
    while i < stop:
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit(cache=True, error_model="numpy")
def np_sum(a: Any, lo: int, n: int) -> float:
    """Sum of ``a[lo:lo+n]`` with NumPy's pairwise summation (bit for bit ``a.sum()``).

    NumPy splits a block longer than 128 into halves (the first a multiple of 8)
    and adds the two sums; the recursion runs on an explicit stack here because
    numba's cache cannot hold a recursive function called from another one.
    """
    if n <= 128:
        return _pairwise_block(a, lo, n)
    depth = 2 * (int(math.log2(n)) + 2)
    f_lo = np.empty(depth, dtype=np.int64)
    f_n = np.empty(depth, dtype=np.int64)
    f_done = np.empty(depth, dtype=np.int64)
    vals = np.empty(depth, dtype=np.float64)
    nv = 0
    f_lo[0] = lo
    f_n[0] = n
    f_done[0] = 0
    top = 1
    while top > 0:
        top -= 1
        blo = f_lo[top]
        bn = f_n[top]
        if bn <= 128:
            vals[nv] = _pairwise_block(a, blo, bn)
            nv += 1
        elif f_done[top] == 1:
            nv -= 1
            vals[nv - 1] = vals[nv - 1] + vals[nv]
        else:
            n2 = bn // 2
            n2 -= n2 % 8
            f_done[top] = 1  # stays below its halves; adds their sums when popped again
            top += 1
            f_lo[top] = blo + n2
            f_n[top] = bn - n2
            f_done[top] = 0
            top += 1
            f_lo[top] = blo
            f_n[top] = n2
            f_done[top] = 0
            top += 1
    return vals[0]


@njit(cache=True, error_model="numpy")
def np_mean(a: Any, n: int) -> float:
    """``a[:n].mean()`` as NumPy computes it (``n >= 1``)."""
    return np_sum(a, 0, n) / n


@njit(cache=True, error_model="numpy")
def np_var(a: Any, n: int, tmp: Any) -> float:
    """``a[:n].var()`` as NumPy computes it; ``tmp`` is scratch of length >= n."""
    mean = np_sum(a, 0, n) / n
    for i in range(n):
        d = a[i] - mean
        tmp[i] = d * d
    return np_sum(tmp, 0, n) / n


# --------------------------------------------------------------------------- state


@njit(cache=True, error_model="numpy")
def push_input(
    psi: float,
    hist: Any,
    ints: Any,
    PX: Any,
    Py: Any,
    xsq: Any,
    D: Any,
    K: Any,
    qdiag: Any,
    kvalid: Any,
    ap: Any,
    an: Any,
    time_features: bool,
    window: int,
) -> None:
    """Append one input; store the training pair it completes and its distance row.

    When ``max_samples`` pairs are already held the oldest leaves and the
    newcomer takes over its ``ap``/``an``: its coefficient ``alpha - alpha*``
    passes to the new pair, which keeps ``sum(alpha - alpha*) = 0`` and the box
    constraints for the fast engine's warm start.  Otherwise the new pair starts
    from ``alpha = alpha* = 0``.
    """
    ms = Py.shape[0]
    n = ints[I_N]
    hlen = ints[I_HLEN]
    cap = hist.shape[0]
    # (hlen >= window holds once n >= window, except while load_state_dict replays)
    if time_features or (n >= window and hlen >= window):
        npairs = ints[I_NP]
        if npairs == ms:
            ints[I_FV] = 0  # the newcomer inherits a coefficient: f changes everywhere
            keep_p = ap[0]
            keep_n = an[0]
            for r in range(ms - 1):
                for c in range(PX.shape[1]):
                    PX[r, c] = PX[r + 1, c]
                Py[r] = Py[r + 1]
                xsq[r] = xsq[r + 1]
                qdiag[r] = qdiag[r + 1]
                kvalid[r] = kvalid[r + 1]
                ap[r] = ap[r + 1]
                an[r] = an[r + 1]
                for c in range(ms - 1):
                    D[r, c] = D[r + 1, c + 1]
                    K[r, c] = K[r + 1, c + 1]
            s = ms - 1
            ap[s] = keep_p
            an[s] = keep_n
        else:
            s = npairs
            ints[I_NP] = npairs + 1
            ap[s] = 0.0
            an[s] = 0.0
        if time_features:
            PX[s, 0] = float(n)
        else:
            for d in range(window):
                PX[s, d] = hist[hlen - window + d]
        Py[s] = psi
        xs = PX[s]
        xsq[s] = dot_fma(xs, xs)
        for t in range(s + 1):
            # libsvm's training distance: (|x_i|^2 + |x_j|^2) - 2 x_i.x_j (symmetric)
            val = (xsq[s] + xsq[t]) - 2.0 * dot_fma(xs, PX[t])
            D[s, t] = val
            D[t, s] = val
        kvalid[s] = 0
    if hlen < cap:
        hist[hlen] = psi
        ints[I_HLEN] = hlen + 1
    else:
        for i in range(cap - 1):
            hist[i] = hist[i + 1]
        hist[cap - 1] = psi
    ints[I_N] = n + 1
    ints[I_CACHED] = 0


@njit(cache=True, error_model="numpy")
def scale_gamma(PX: Any, npairs: int, tmp: Any, tmp2: Any) -> float:
    """scikit-learn's ``gamma="scale"``: ``1 / (d * X.var())``, or 1 if the variance is 0
    (or so small that the quotient overflows)."""
    d = PX.shape[1]
    m = 0
    for c in range(npairs):
        for j in range(d):
            tmp[m] = PX[c, j]
            m += 1
    var = np_var(tmp, m, tmp2)
    if var != 0.0:
        g = 1.0 / (d * var)
        # a variance so small that 1 / (d var) overflows counts as zero (scikit-learn
        # would fit with gamma = inf and fail on the non-finite coefficients)
        if math.isfinite(g):
            return g
    return 1.0


_F32_MIN_NORMAL = 2.0**-126
_F32_ZERO_BELOW = 2.0**-151  # below this the float32 rounding of exp is 0 beyond doubt
_F32_MAX = 2.0**127
_MID_MARGIN = 1024  # double ulps; exp_fast and the C library's exp are both within 4


@njit(cache=True, error_model="numpy")
def _exp_row_f32(row_d: Any, row_k: Any, m: int, gamma: float) -> None:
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
        low = _float_to_bits(v) & 0x1FFFFFFF
        near_mid = abs(low - 0x10000000) <= _MID_MARGIN
        odd_range = ((v < _F32_MIN_NORMAL) & (v >= _F32_ZERO_BELOW)) | (v >= _F32_MAX)
        nflag += near_mid | odd_range
    if nflag == 0:
        return
    for t in range(m):
        x = -gamma * row_d[t]
        v = exp_fast(x)
        low = _float_to_bits(v) & 0x1FFFFFFF
        near_mid = abs(low - 0x10000000) <= _MID_MARGIN
        odd_range = ((v < _F32_MIN_NORMAL) & (v >= _F32_ZERO_BELOW)) | (v >= _F32_MAX)
        if near_mid | odd_range:
            row_k[t] = np.float64(np.float32(math.exp(x)))


@njit(cache=True, error_model="numpy")
def is_toeplitz(PX: Any, n: int, time_features: bool) -> bool:
    """With time features the squared distances are exactly ``(s - t)^2`` (integers far
    below 2^53), so the kernel matrix is Toeplitz: ``n`` exp evaluations suffice."""
    return time_features and n > 0 and PX[n - 1, 0] < 2.0**25


@njit(cache=True, error_model="numpy")
def _fill_toeplitz(K: Any, e: Any, n: int) -> None:
    for s in range(n):
        row = K[s]
        for t in range(s):
            row[t] = e[s - t]
        for t in range(s, n):
            row[t] = e[t - s]


@njit(cache=True, error_model="numpy")
def _kernel_exact(
    fl: Any,
    PX: Any,
    D: Any,
    K: Any,
    qdiag: Any,
    kvalid: Any,
    n: int,
    gamma: float,
    time_features: bool,
    e: Any,
) -> None:
    """Kernel rows for the exact engine: ``float32(exp(-gamma D))`` (libsvm's Qfloat),
    stored as float64, and the diagonal in double.  Only rows not valid for
    ``gamma`` are computed (one per input when gamma is fixed); ``e`` (>= n,) is scratch."""
    if fl[F_KGAMMA] != gamma:  # also true for the initial NaN
        fl[F_KGAMMA] = gamma
        if is_toeplitz(PX, n, time_features):
            _exp_row_f32(D[0], e, n, gamma)  # D[0, k] = k^2 = D[s, s + k]
            _fill_toeplitz(K, e, n)
        else:
            # lower triangle row by row, then mirrored (D is symmetric bit for bit)
            for s in range(n):
                _exp_row_f32(D[s], K[s], s + 1, gamma)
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
        _exp_row_f32(D[s], K[s], n, gamma)
        for t in range(n):
            K[t, s] = K[s, t]
        qdiag[s] = math.exp(-gamma * D[s, s])
        kvalid[s] = 1


@njit(cache=True, error_model="numpy")
def query_point(hist: Any, ints: Any, q: Any, time_features: bool) -> None:
    """The point at which the next input is forecast."""
    if time_features:
        q[0] = float(ints[I_N])
    else:
        k = q.shape[0]
        hlen = ints[I_HLEN]
        for d in range(k):
            q[d] = hist[hlen - k + d]


@njit(cache=True, error_model="numpy")
def _predict(q: Any, PX: Any, coef: Any, npairs: int, gamma: float, rho: float, diff: Any) -> float:
    """libsvm's decision value: sum over support vectors (training order) minus rho."""
    total = 0.0
    d = PX.shape[1]
    for c in range(npairs):
        a = coef[c]
        if math.fabs(a) > 0.0:
            for j in range(d):
                diff[j] = q[j] - PX[c, j]
            total += a * math.exp(-gamma * dot_fma(diff, diff))
    return total - rho


@njit(cache=True, error_model="numpy")
def fallback_mean(hist: Any, ints: Any) -> float:
    """Ambiguity A9: the mean of the inputs so far (NumPy's summation), 0 before any."""
    if ints[I_N] == 0:
        return 0.0
    return np_mean(hist, ints[I_HLEN])


# --------------------------------------------------------------------------- libsvm SMO


@njit(cache=True, error_model="numpy")
def _status(a: float, C: float) -> int:
    if a >= C:
        return UPPER
    if a <= 0.0:
        return LOWER
    return FREE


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
    gmax2 = -np.inf
    gmax_idx = -1
    gmin_idx = -1
    obj_diff_min = np.inf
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
    # quad_coef = QD_i + QD_j - 2 y_i Q_ij = QD_i + QD_j - 2 K_ij in both halves (exact signs)
    for j in range(n):
        if s_pos[j] != LOWER:
            g = g_pos[j]
            grad_diff = gmax + g
            if g >= gmax2:
                gmax2 = g
            if grad_diff > 0.0:
                quad = qdi + q_pos[j] - 2.0 * row[j]
                if quad > 0.0:
                    obj = -(grad_diff * grad_diff) / quad
                else:
                    obj = -(grad_diff * grad_diff) / TAU
                if obj <= obj_diff_min:
                    gmin_idx = j
                    obj_diff_min = obj
    for j in range(n):
        if s_neg[j] != UPPER:
            g = g_neg[j]
            grad_diff = gmax - g
            if -g >= gmax2:
                gmax2 = -g
            if grad_diff > 0.0:
                quad = qdi + q_neg[j] - 2.0 * row[j]
                if quad > 0.0:
                    obj = -(grad_diff * grad_diff) / quad
                else:
                    obj = -(grad_diff * grad_diff) / TAU
                if obj <= obj_diff_min:
                    gmin_idx = j + n
                    obj_diff_min = obj
    if gmax + gmax2 < tol or gmin_idx == -1:
        return -1, -1
    return gmax_idx, gmin_idx


@njit(cache=True, error_model="numpy")
def _select_general(
    active_size: int, y: Any, G: Any, st: Any, idx: Any, QD: Any, K: Any, tol: float
) -> tuple[int, int]:
    """libsvm's ``select_working_set`` (WSS 2) on a permuted active set."""
    gmax = -np.inf
    gmax2 = -np.inf
    gmax_idx = -1
    gmin_idx = -1
    obj_diff_min = np.inf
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
    for j in range(active_size):
        if y[j] == 1:
            if st[j] != LOWER:
                grad_diff = gmax + G[j]
                if G[j] >= gmax2:
                    gmax2 = G[j]
                if grad_diff > 0.0:
                    quad = qdi + QD[j] - 2.0 * K[ii, idx[j]]
                    if quad > 0.0:
                        obj = -(grad_diff * grad_diff) / quad
                    else:
                        obj = -(grad_diff * grad_diff) / TAU
                    if obj <= obj_diff_min:
                        gmin_idx = j
                        obj_diff_min = obj
        elif st[j] != UPPER:
            grad_diff = gmax - G[j]
            if -G[j] >= gmax2:
                gmax2 = -G[j]
            if grad_diff > 0.0:
                quad = qdi + QD[j] - 2.0 * K[ii, idx[j]]
                if quad > 0.0:
                    obj = -(grad_diff * grad_diff) / quad
                else:
                    obj = -(grad_diff * grad_diff) / TAU
                if obj <= obj_diff_min:
                    gmin_idx = j
                    obj_diff_min = obj
    if gmax + gmax2 < tol or gmin_idx == -1:
        return -1, -1
    return gmax_idx, gmin_idx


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


@njit(cache=True, error_model="numpy")
def libsvm_solve(
    n: int,
    Py: Any,
    K: Any,
    qdiag: Any,
    C: float,
    epsilon: float,
    tol: float,
    shrinking: bool,
    max_iter: int,
    alpha: Any,
    G: Any,
    Gbar: Any,
    p: Any,
    QD: Any,
    y: Any,
    st: Any,
    active: Any,
    idx: Any,
    events: Any,
    coef: Any,
) -> tuple[float, int]:
    """Cold-start epsilon-SVR SMO, operation for operation as libsvm in scikit-learn 1.9.

    Args:
        n: number of training pairs ``l`` (rows ``0..n-1`` of ``Py``, ``K``, ``qdiag``).
        Py: (>= l,) targets.
        K: (>= l, >= l) float64 holding float32-rounded kernel values (libsvm's ``Qfloat``).
        qdiag: (>= l,) the kernel diagonal in double.
        C, epsilon, tol, shrinking, max_iter: the SVR's settings (``max_iter=-1``: no limit).
        alpha, G, Gbar, p, QD: (>= 2l,) float64 scratch; y, st: (>= 2l,) int8 scratch;
            active, idx, events: (>= 2l,) int64 scratch.
        coef: (>= l,) output, ``alpha_i - alpha*_i`` in training order.

    Returns:
        ``(rho, n_iter)``: the decision function is ``sum_i coef_i K(x_i, x) - rho``.
    """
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
        st[i] = _status(alpha[i], C)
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
        if y[i] != y[j]:
            # Q_ij = y_i y_j K = -K
            quad = QD[i] + QD[j] + 2.0 * (-kij)
            if quad <= 0.0:
                quad = TAU
            delta = (-G[i] - G[j]) / quad
            diff = alpha[i] - alpha[j]
            alpha[i] += delta
            alpha[j] += delta
            if diff > 0.0:
                if alpha[j] < 0.0:
                    alpha[j] = 0.0
                    alpha[i] = diff
            elif alpha[i] < 0.0:
                alpha[i] = 0.0
                alpha[j] = -diff
            if diff > C - C:
                if alpha[i] > C:
                    alpha[i] = C
                    alpha[j] = C - diff
            elif alpha[j] > C:
                alpha[j] = C
                alpha[i] = C + diff
        else:
            quad = QD[i] + QD[j] - 2.0 * kij
            if quad <= 0.0:
                quad = TAU
            delta = (G[i] - G[j]) / quad
            total = alpha[i] + alpha[j]
            alpha[i] -= delta
            alpha[j] += delta
            if total > C:
                if alpha[i] > C:
                    alpha[i] = C
                    alpha[j] = total - C
            elif alpha[j] < 0.0:
                alpha[j] = 0.0
                alpha[i] = total
            if total > C:
                if alpha[j] > C:
                    alpha[j] = C
                    alpha[i] = total - C
            elif alpha[i] < 0.0:
                alpha[i] = 0.0
                alpha[j] = total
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
        st[i] = _status(alpha[i], C)
        st[j] = _status(alpha[j], C)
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
    """libsvm's ``calculate_rho``: mean of ``y_i G_i`` over free variables, else the midpoint."""
    nr_free = 0
    ub = np.inf
    lb = -np.inf
    sum_free = 0.0
    for i in range(active_size):
        yg = G[i] if y[i] == 1 else -G[i]
        if st[i] == UPPER:
            if y[i] == -1:
                ub = min(ub, yg)
            else:
                lb = max(lb, yg)
        elif st[i] == LOWER:
            if y[i] == 1:
                ub = min(ub, yg)
            else:
                lb = max(lb, yg)
        else:
            nr_free += 1
            sum_free += yg
    if nr_free > 0:
        return sum_free / nr_free
    return (ub + lb) / 2


# --------------------------------------------------------------------------- exact engine


@njit(cache=True, error_model="numpy")
def forecast_exact(
    hist: Any,
    ints: Any,
    fl: Any,
    PX: Any,
    Py: Any,
    D: Any,
    K: Any,
    qdiag: Any,
    kvalid: Any,
    wf: Any,
    wi: Any,
    wb: Any,
    wv: Any,
    time_features: bool,
    min_samples: int,
    C: float,
    epsilon: float,
    gamma: float,
    tol: float,
    shrinking: bool,
    max_iter: int,
) -> float:
    """Forecast of the next input by a cold libsvm solve on the current pairs.

    ``gamma <= 0`` selects scikit-learn's ``"scale"`` rule.  Scratch: ``wf`` (8, 2ms)
    float64, ``wi`` (3, 2ms) int64, ``wb`` (2, 2ms) int8, ``wv`` (2, ms*d) float64.
    """
    if ints[I_CACHED] == 1:
        return fl[F_FORECAST]
    npairs = ints[I_NP]
    if npairs < min_samples:
        f = fallback_mean(hist, ints)
    else:
        d = PX.shape[1]
        g = gamma if gamma > 0.0 else scale_gamma(PX, npairs, wv[0], wv[1])
        _kernel_exact(fl, PX, D, K, qdiag, kvalid, npairs, g, time_features, wv[1])
        coef = wf[5]
        rho, _ = libsvm_solve(
            npairs,
            Py,
            K,
            qdiag,
            C,
            epsilon,
            tol,
            shrinking,
            max_iter,
            wf[0],
            wf[1],
            wf[2],
            wf[3],
            wf[4],
            wb[0],
            wb[1],
            wi[0],
            wi[1],
            wi[2],
            coef,
        )
        q = wv[0][:d]
        query_point(hist, ints, q, time_features)
        f = _predict(q, PX, coef, npairs, g, rho, wv[1][:d])
    fl[F_FORECAST] = f
    ints[I_CACHED] = 1
    return f


@njit(cache=True, error_model="numpy", nogil=True)
def run_exact(
    psis: Any,
    out: Any,
    hist: Any,
    ints: Any,
    fl: Any,
    PX: Any,
    Py: Any,
    xsq: Any,
    D: Any,
    K: Any,
    qdiag: Any,
    kvalid: Any,
    ap: Any,
    an: Any,
    wf: Any,
    wi: Any,
    wb: Any,
    wv: Any,
    time_features: bool,
    window: int,
    min_samples: int,
    C: float,
    epsilon: float,
    gamma: float,
    tol: float,
    shrinking: bool,
    max_iter: int,
) -> None:
    """``out[j] = forecast; push(psis[j])`` for every input, in one compiled loop."""
    for j in range(psis.shape[0]):
        out[j] = forecast_exact(
            hist,
            ints,
            fl,
            PX,
            Py,
            D,
            K,
            qdiag,
            kvalid,
            wf,
            wi,
            wb,
            wv,
            time_features,
            min_samples,
            C,
            epsilon,
            gamma,
            tol,
            shrinking,
            max_iter,
        )
        push_input(
            psis[j], hist, ints, PX, Py, xsq, D, K, qdiag, kvalid, ap, an, time_features, window
        )
