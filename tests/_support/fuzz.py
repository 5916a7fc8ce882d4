"""Shared pieces of the fuzz suite: hostile values, state comparison, the contract check.

The contract (issue 11, docs/reliability.md): a public call either returns or raises an
``sgeval.errors`` type; a rejected call leaves the object's ``state_dict`` exactly as it
was; finite input within ``MAX_INPUT`` never gives NaN.
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from hypothesis import settings
from hypothesis import strategies as st

from sgeval.errors import LifecycleError, SGEvalError

#: What may escape a public call: the sgeval errors (LifecycleError is a RuntimeError
#: for calls made out of order).
CLEAN = (SGEvalError, LifecycleError)

#: Keeps the suite within about a minute of CI time on two cores.
# CI (CI=true) replays a fixed set of examples, so that a landing never depends on the
# draw; local runs explore new examples each time, which is how new bugs are found.
_CI = bool(os.environ.get("CI"))
FUZZ = settings(max_examples=60, deadline=None, database=None, derandomize=_CI)
FUZZ_SLOW = settings(max_examples=20, deadline=None, database=None, derandomize=_CI)

BOUND = 1e100  # sgeval._validation.MAX_INPUT

finite = st.floats(allow_nan=False, allow_infinity=False)
in_bound = st.floats(min_value=-BOUND, max_value=BOUND, allow_nan=False)
moderate = st.floats(min_value=-50.0, max_value=50.0, allow_nan=False)

#: Scalars of every awkward kind.
junk_scalar = st.one_of(
    st.floats(),  # NaN and inf included
    st.integers(min_value=-(10**400), max_value=10**400),
    st.sampled_from([None, True, False, "x", "", b"1", 1j, object(), [], {}, (), np.nan]),
    st.sampled_from([np.float32(1.5), np.int64(-3), np.uint64(2**63), np.bool_(True)]),
)


def _arrays(elements: st.SearchStrategy[Any]) -> st.SearchStrategy[Any]:
    return st.lists(elements, min_size=0, max_size=6).map(np.asarray) | st.lists(
        st.lists(elements, min_size=0, max_size=3), min_size=0, max_size=3
    )


#: Anything a caller might pass where an array or a scalar is expected.
junk = st.one_of(
    junk_scalar,
    _arrays(finite),
    st.lists(junk_scalar, max_size=5),  # plain lists: np.asarray of them may fail
    st.lists(st.lists(junk_scalar, max_size=3), max_size=3),
    st.lists(in_bound, min_size=1, max_size=8).map(lambda v: np.asarray(v)),
    st.just([[1.0, 2.0], [3.0]]),  # ragged
    st.just(np.zeros((2, 0))),
)


def run_clean(call: Callable[[], Any]) -> tuple[bool, Any]:
    """``(True, result)`` or ``(False, error)`` for an sgeval error; anything else fails."""
    try:
        return True, call()
    except CLEAN as exc:
        assert str(exc), "an error must say what is wrong"
        return False, exc


def same(a: Any, b: Any) -> bool:
    """Deep equality of states: arrays (and torch tensors) by value and dtype, NaN equal
    to NaN."""
    if type(a).__module__.startswith("torch") and hasattr(a, "detach"):
        a = a.detach().cpu().numpy()
    if type(b).__module__.startswith("torch") and hasattr(b, "detach"):
        b = b.detach().cpu().numpy()
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a_arr, b_arr = np.asarray(a), np.asarray(b)
        if a_arr.shape != b_arr.shape or a_arr.dtype != b_arr.dtype:
            return False
        if a_arr.dtype.kind in "fc":
            return bool(np.array_equal(a_arr, b_arr, equal_nan=True))
        return bool(np.array_equal(a_arr, b_arr))
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return set(a) == set(b) and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if hasattr(a, "state_dict") and hasattr(b, "state_dict"):
        return same(a.state_dict(), b.state_dict())
    try:
        return bool(a == b)
    except Exception:
        return a is b


def rejected_changes_nothing(obj: Any, call: Callable[[], Any]) -> tuple[bool, Any]:
    """Run ``call``; if it is rejected, assert that ``obj.state_dict()`` did not change."""
    before = copy.deepcopy(obj.state_dict())
    ok, out = run_clean(call)
    if not ok:
        assert same(obj.state_dict(), before), f"state changed after rejecting: {out}"
    return ok, out


def no_nan(value: Any) -> bool:
    arr = np.asarray(value, dtype=np.float64)
    return not np.any(np.isnan(arr))


# -- tampering with state dicts -------------------------------------------------------------
def _paths(obj: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(obj, Mapping):
        for k, v in obj.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(obj, list | tuple):
        for i, v in enumerate(obj):
            out += _paths(v, (*prefix, i))
    elif isinstance(obj, np.ndarray) and obj.ndim == 1 and obj.size <= 64:
        out += [(*prefix, i) for i in range(obj.size)]
    return out


def _set(obj: Any, path: tuple[Any, ...], value: Any) -> Any:
    if not path:
        return value
    head, rest = path[0], path[1:]
    if isinstance(obj, Mapping):
        new = dict(obj)
        new[head] = _set(obj[head], rest, value)
        return new
    if isinstance(obj, tuple):
        items = list(obj)
        items[head] = _set(obj[head], rest, value)
        return tuple(items)
    if isinstance(obj, list):
        items = list(obj)
        items[head] = _set(obj[head], rest, value)
        return items
    arr = np.array(obj, copy=True)
    try:
        arr[head] = value
    except (TypeError, ValueError, OverflowError):
        return value  # the whole array replaced by the junk value instead
    return arr


def _delete(obj: Any, path: tuple[Any, ...]) -> Any:
    if len(path) == 1 and isinstance(obj, Mapping):
        return {k: v for k, v in obj.items() if k != path[0]}
    if len(path) >= 1 and isinstance(obj, Mapping | list | tuple) and len(path) > 1:
        return _set(obj, path[:1], _delete(obj[path[0]], path[1:]))
    return obj


tamper_value = st.one_of(
    junk,
    st.sampled_from([1e9, -1.0, 0.5, 2**53, 1e300, -1e300, float("nan"), float("inf"), None]),
)


@st.composite
def tampered(draw: st.DrawFn, state: Mapping[str, Any]) -> Any:
    """A copy of ``state`` with one to three random edits (set, delete, add a key)."""
    out: Any = copy.deepcopy(dict(state))
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(out)
        kind = draw(st.sampled_from(["set", "set", "set", "delete", "add"]))
        path = draw(st.sampled_from(paths))
        if kind == "set":
            out = _set(out, path, draw(tamper_value))
        elif kind == "delete" and path:
            out = _delete(out, path)
        elif isinstance(out, dict):
            out = {**out, "extra": draw(tamper_value)}
    return out
