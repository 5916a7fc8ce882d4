"""Borrowed views of a predictor's arrays: compiled loops that do no reference counting.

Numba counts references to every array it holds: each array taken out of a state
tuple, and each array passed to a function that is not inlined, costs an atomic
increment and decrement of the array's ``MemInfo`` (``NRT_incref`` and
``NRT_decref``).  The engines pass their state tuples (:class:`.window.State` has 16
arrays) to a few functions per input and their arrays to a few helpers per solver
iteration; in the compiled loop of one benchmark configuration, borrowing the two
tuples alone cut the time per input by a third (docs/performance.md, "Reference counting
and whole-tuple calls").

:func:`borrowed` returns the same tuple of arrays with each ``MemInfo`` (and the
parent object) set to null.  The views share the data, shape and strides of the
originals and have the same numba type, so every function compiled for the originals
runs on them unchanged; numba's reference-count operations on a null ``MemInfo``
return at once.  The arithmetic is untouched, so results are equal bit for bit.

A borrowed view owns nothing: it is valid only while the tuple it was made from is
alive.  Use it only inside one compiled call whose arguments hold the originals, and
never return it or store it anywhere that outlives the call.
"""

from __future__ import annotations

from typing import Any

from numba import njit
from numba.core import cgutils, types
from numba.extending import intrinsic
from numba.np.arrayobj import make_array

__all__ = ["borrowed"]


def _borrow_array(context: Any, builder: Any, aryty: Any, value: Any) -> Any:
    """The array struct ``value`` of type ``aryty`` with its MemInfo and parent null."""
    src = make_array(aryty)(context, builder, value=value)
    dst = make_array(aryty)(context, builder)
    for field in ("nitems", "itemsize", "data", "shape", "strides"):
        setattr(dst, field, getattr(src, field))
    dst.meminfo = cgutils.get_null_value(dst.meminfo.type)
    dst.parent = cgutils.get_null_value(dst.parent.type)
    return dst._getvalue()


@intrinsic
def _borrowed_intrinsic(typingctx: Any, tup: Any) -> Any:
    """The tuple ``tup`` with each array member borrowed (:func:`borrowed`)."""
    if not isinstance(tup, types.BaseTuple):
        return None
    sig = tup(tup)
    member_types: tuple[Any, ...] = tuple(tup)  # type: ignore[arg-type]

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        out = cgutils.get_null_value(context.get_value_type(tup))
        for k, memberty in enumerate(member_types):
            member = builder.extract_value(args[0], k)
            if isinstance(memberty, types.Array):
                member = _borrow_array(context, builder, memberty, member)
            else:
                context.nrt.incref(builder, memberty, member)
            out = builder.insert_value(out, member, k)
        return out

    return sig, codegen


@njit(cache=True, inline="always")
def borrowed(tup: Any) -> Any:
    """``tup`` (a tuple or NamedTuple) with each array member replaced by a borrowed view
    of the same memory (module docstring); members that are not arrays are kept."""
    return _borrowed_intrinsic(tup)  # type: ignore[call-arg]
