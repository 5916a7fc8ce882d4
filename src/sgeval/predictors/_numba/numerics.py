"""Exact arithmetic for the compiled engines: numba intrinsics, ``exp``, dot products, sums.

* :func:`fma`, :func:`select`, :func:`vmax`: one LLVM instruction each (``llvm.fma``,
  ``select``, ``llvm.maxnum``).  LLVM's loop vectoriser turns a float reduction into
  vector code only when it is built from ``select`` and ``maxnum``; numba's float
  ternaries and ``max`` compile to branches it does not recognise (its integer ``max``
  and ``min`` do vectorise).  None of them rounds differently from the branchy form
  (``vmax`` returns one of its arguments, up to the sign of a zero among equal values).
* :func:`ordered_bits`: an int64 in the order of a float64, so that an integer key
  can carry a value and a position through one vector reduction.
* :func:`dot_fma`: a dot product as OpenBLAS's ``ddot`` forms short vectors;
  :func:`dot_plain`: the textbook one (KRR, RLS).
* :func:`exp_fast` (degree 13, within 2 ulp of the C library) and :func:`exp_poly7`
  (degree 7, relative 7.5e-9): ``exp`` without a library call, so loops of it vectorise.
* :func:`np_sum`, :func:`np_mean`, :func:`np_var`: NumPy's pairwise summation, bit for bit.

Never compile :func:`exp_reduce` (or :func:`exp_reduce_in_range`), or anything that
inlines it, with ``fastmath``
including ``reassoc``: LLVM then folds ``(x + 1.5 2^52) - 1.5 2^52`` to ``x`` and the
result silently becomes ``2^k``.  The only fast-math flags in this package are
:data:`NO_NAN`, on the fast engine's working-set reductions and the bounds of its
intercept rule (:mod:`.warm`), which call no ``exp``.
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
    "NO_NAN",
    "dot_fma",
    "dot_form",
    "dot_plain",
    "exp_fast",
    "exp_fast_array",
    "exp_poly7",
    "exp_poly7_array",
    "exp_poly7_in_range",
    "exp_reduce",
    "exp_reduce_in_range",
    "float_to_bits",
    "fma",
    "np_mean",
    "np_sum",
    "np_var",
    "ordered_bits",
    "select",
    "vmax",
    "vmin",
]

# --------------------------------------------------------------------------- intrinsics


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


def _bitcast(kind: Any, src: Any, dst: Any, dst_ir: Any) -> Any:
    """An intrinsic that reinterprets the bits of a ``kind`` value, cast to ``src``, as a
    ``dst`` (``dst_ir`` in LLVM)."""

    @intrinsic
    def impl(typingctx: Any, v: Any) -> Any:
        if not isinstance(v, kind):
            return None
        sig = dst(v)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            val = context.cast(builder, args[0], signature.args[0], src)
            return builder.bitcast(val, dst_ir)

        return sig, codegen

    return impl


_bits_to_float_intrinsic = _bitcast(types.Integer, types.int64, types.float64, ir.DoubleType())
_float_to_bits_intrinsic = _bitcast(types.Float, types.float64, types.int64, ir.IntType(64))


@njit(cache=True, inline="always")
def fma(a: float, b: float, c: float) -> float:
    """``a * b + c`` with one rounding."""
    return _fma_intrinsic(a, b, c)  # type: ignore[call-arg]


@njit(cache=True, inline="always")
def _bits_to_float(v: int) -> float:
    """The float64 whose bits are the int64 ``v``."""
    return _bits_to_float_intrinsic(v)


@njit(cache=True, inline="always")
def float_to_bits(v: float) -> int:
    """The bits of the float64 ``v`` as an int64."""
    return _float_to_bits_intrinsic(v)


def _binary_f64(name: str) -> Any:
    @intrinsic
    def impl(typingctx: Any, a: Any, b: Any) -> Any:
        if not all(isinstance(t, types.Float) for t in (a, b)):
            return None
        sig = types.float64(a, b)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            dbl = ir.DoubleType()
            fn = cgutils.get_or_insert_function(
                builder.module, ir.FunctionType(dbl, [dbl, dbl]), name
            )
            vals = [
                context.cast(builder, v, t, types.float64)
                for v, t in zip(args, signature.args, strict=True)
            ]
            return builder.call(fn, vals)

        return sig, codegen

    return impl


_maxnum_intrinsic = _binary_f64("llvm.maxnum.f64")
_minnum_intrinsic = _binary_f64("llvm.minnum.f64")


@intrinsic
def _select_intrinsic(typingctx: Any, cond: Any, a: Any, b: Any) -> Any:
    """``cond ? a : b`` as one LLVM ``select`` (no branch)."""
    if not isinstance(cond, types.Boolean) or not all(isinstance(t, types.Float) for t in (a, b)):
        return None
    sig = types.float64(cond, a, b)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        c = context.cast(builder, args[0], signature.args[0], types.boolean)
        x = context.cast(builder, args[1], signature.args[1], types.float64)
        y = context.cast(builder, args[2], signature.args[2], types.float64)
        return builder.select(c, x, y)

    return sig, codegen


@njit(cache=True, inline="always")
def vmax(a: float, b: float) -> float:
    """The larger of ``a`` and ``b`` (``llvm.maxnum``)."""
    return _maxnum_intrinsic(a, b)


@njit(cache=True, inline="always")
def vmin(a: float, b: float) -> float:
    """The smaller of ``a`` and ``b`` (``llvm.minnum``)."""
    return _minnum_intrinsic(a, b)


@njit(cache=True, inline="always")
def select(cond: bool, a: float, b: float) -> float:
    """``a if cond else b`` as one ``select`` instruction."""
    return _select_intrinsic(cond, a, b)  # type: ignore[call-arg]


_MAGNITUDE = 0x7FFFFFFFFFFFFFFF


@njit(cache=True, inline="always")
def ordered_bits(x: float) -> int:
    """An int64 whose signed order is the order of the float64 ``x`` (``x`` not NaN;
    ``-0.0`` comes before ``0.0``): the bits of ``x``, with the magnitude bits flipped
    when ``x`` is negative.  Clearing its low bits keeps the order (weakly)."""
    k = float_to_bits(x)
    return k ^ ((k >> 63) & _MAGNITUDE)


# --------------------------------------------------------------------------- exp and dot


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


@njit(cache=True, error_model="numpy", inline="always")
def dot_plain(a: Any, b: Any, n: int) -> float:
    """``a[0] b[0] + ... + a[n-1] b[n-1]``, added left to right (no fused multiply-add)."""
    s = 0.0
    for i in range(n):
        s += a[i] * b[i]
    return s


@njit(cache=True, error_model="numpy", inline="always")
def dot_form(a: Any, b: Any, fused: bool) -> float:
    """:func:`dot_fma` if ``fused``, else :func:`dot_plain` (the two ways a BLAS forms a
    short dot product: :mod:`sgeval.predictors.blas`)."""
    return dot_fma(a, b) if fused else dot_plain(a, b, a.shape[0])


NO_NAN = frozenset({"nnan", "nsz"})
"""``fastmath`` flags that change no result of a function whose operands are never NaN
and that never observes the sign of a zero: without NaNs ``llvm.maxnum``
lowers to one ``vmaxpd`` instead of a compare and blend per lane, and ``nsz``
lets LLVM choose either zero among equal ones.  No ``reassoc``, ``contract`` or ``ninf``
(the reductions use infinite sentinels)."""

_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_ROUND_SHIFT = 6755399441055744.0  # 1.5 * 2**52
_ROUND_SHIFT_BITS = 0x4338000000000000  # its bit pattern


@njit(cache=True, inline="always")
def _exp_clamp(x: float) -> float:
    """``x`` clamped to ``[-708, 708]``, where ``2^k`` of the reduction stays normal."""
    x = -708.0 if x < -708.0 else x
    return 708.0 if x > 708.0 else x


@njit(cache=True, inline="always")
def exp_reduce(x: float) -> tuple[float, float]:
    """``x = k ln2 + r`` with ``|r| <= ln2 / 2``; returns ``(r, 2^k)``.  ``x`` is clamped
    to ``[-708, 708]``, then reduced by :func:`exp_reduce_in_range`."""
    return exp_reduce_in_range(_exp_clamp(x))


@njit(cache=True, inline="always")
def exp_reduce_in_range(x: float) -> tuple[float, float]:
    """:func:`exp_reduce` of an ``x`` already within ``[-708, 708]`` (no clamps).  ``k``
    is rounded by adding 1.5 * 2^52, and ``2^k`` is built from its bits, so no
    float-to-int conversion blocks vectorisation.  Never compile it (or a caller that
    inlines it) with ``fastmath`` including ``reassoc``: LLVM then folds
    ``(x + 1.5 2^52) - 1.5 2^52`` to ``x`` and the result silently becomes 2^k."""
    shifted = x * _LOG2E + _ROUND_SHIFT
    kf = shifted - _ROUND_SHIFT
    r = fma(-kf, _LN2_LO, fma(-kf, _LN2_HI, x))
    k = float_to_bits(shifted) - _ROUND_SHIFT_BITS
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
    return _taylor_tail(fma(p, r, 1.0 / 5040.0), r) * scale


@njit(cache=True, error_model="numpy")
def exp_fast_array(x: Any, out: Any) -> None:
    """``out[i] = exp_fast(x[i])`` (vectorised)."""
    for i in range(x.shape[0]):
        out[i] = exp_fast(x[i])


@njit(cache=True, inline="always")
def _taylor_tail(p: float, r: float) -> float:
    """The last seven Horner steps of ``exp``'s Taylor polynomial in ``r``, from ``p``
    (the coefficient so far of ``r^7``): ``((p r + 1/6!) r + ... + 1) r + 1``, each
    step one fused multiply-add."""
    p = fma(p, r, 1.0 / 720.0)
    p = fma(p, r, 1.0 / 120.0)
    p = fma(p, r, 1.0 / 24.0)
    p = fma(p, r, 1.0 / 6.0)
    p = fma(p, r, 0.5)
    p = fma(p, r, 1.0)
    return fma(p, r, 1.0)


@njit(cache=True, inline="always")
def exp_poly7(x: float) -> float:
    """``exp(x)`` to a relative 7.5e-9 on ``[-708, 708]``: range reduction
    (:func:`exp_reduce`) and a degree-7 Taylor polynomial (remainder at most
    ``(ln2/2)^8 e^(ln2/2) / 8!``)."""
    return exp_poly7_in_range(_exp_clamp(x))


@njit(cache=True, inline="always")
def exp_poly7_in_range(x: float) -> float:
    """:func:`exp_poly7` of an ``x`` already within ``[-708, 708]``: the same bits, without
    the two clamps (for callers that bound ``x`` themselves, in fewer instructions)."""
    r, scale = exp_reduce_in_range(x)
    return _taylor_tail(1.0 / 5040.0, r) * scale


@njit(cache=True, error_model="numpy")
def exp_poly7_array(x: Any, out: Any) -> None:
    """``out[i] = exp_poly7(x[i])`` (vectorised)."""
    for i in range(x.shape[0]):
        out[i] = exp_poly7(x[i])


# --------------------------------------------------------------------------- NumPy's sums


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
