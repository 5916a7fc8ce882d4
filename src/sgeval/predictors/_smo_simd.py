"""Branch-free building blocks for the compiled SMO loops (numba intrinsics).

LLVM's loop vectoriser turns a reduction into vector code only when its
operations are ``select`` instructions and ``llvm.maxnum``/``llvm.minnum``
calls; numba's ternaries and ``max``/``min`` compile to branches and compares
it does not recognise.  These helpers emit exactly those instructions.  They
round nothing: ``vmax``/``vmin`` return one of their arguments and ``select``
one of its two values, so code built from them stays bit for bit what the
branchy form computes (up to the sign of a zero among equal values).
"""

from __future__ import annotations

from typing import Any

from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["select", "vmax", "vmin"]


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
