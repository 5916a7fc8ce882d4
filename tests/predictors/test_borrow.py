"""Borrowed views (``_numba.borrow.borrowed``): same memory, same values, same types.

The engines' compiled loops run on borrowed views of their state tuples; these tests
check that a view is the original's memory (writes through it land in the original)
with the original's shape, strides and numba type, and that members that are not
arrays pass through unchanged.  That the engines' results are unchanged is checked by
the agreement tests (the exact engine against scikit-learn, bit for bit).
"""

from __future__ import annotations

import sys
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from sgeval.predictors._numba.borrow import borrowed


class _Pair(NamedTuple):
    a: Any
    b: Any


@njit(cache=False)
def _write_through(tup: Any, value: float) -> float:
    view = borrowed(tup)
    view.a[1, 2] = value
    view.b[0] += 1.0
    # the view reads what the original holds, element for element
    return view.a.sum() + view.b.sum()


@njit(cache=False)
def _geometry(tup: Any) -> tuple[int, int, int, int]:
    view = borrowed(tup)
    return view.a.shape[0], view.a.shape[1], view.a.strides[0], view.b.shape[0]


@njit(cache=False)
def _mixed(tup: Any) -> tuple[float, int, float]:
    view = borrowed(tup)
    return view[0][0], view[1], view[2]


@njit(cache=False)
def _slices(tup: Any) -> float:
    view = borrowed(tup)
    row = view.a[1]  # a view of a view: no owner either
    return row[2] + view.b[1:].sum()


def test_writes_through_a_view_reach_the_original() -> None:
    a = np.arange(12.0).reshape(3, 4)
    b = np.zeros(5)
    total = _write_through(_Pair(a, b), 100.0)
    assert a[1, 2] == 100.0
    assert b[0] == 1.0
    assert total == a.sum() + b.sum()


def test_a_view_has_the_original_geometry() -> None:
    a = np.zeros((3, 7))
    b = np.zeros(9)
    assert _geometry(_Pair(a, b)) == (3, 7, a.strides[0], 9)
    assert len(_geometry.signatures) == 1


@njit(cache=False)
def _total(tup: Any) -> float:
    return tup.a.sum() + tup.b.sum()


@njit(cache=False)
def _total_of_view(tup: Any) -> float:
    return _total(borrowed(tup))


def test_a_view_has_the_original_numba_type() -> None:
    pair = _Pair(np.arange(6.0).reshape(2, 3), np.ones(4))
    assert _total_of_view(pair) == _total(pair) == 19.0
    # called with the original from Python and with the view from compiled code, the
    # function was compiled once: the two have the same numba type
    assert len(_total.signatures) == 1


def test_members_that_are_not_arrays_pass_through() -> None:
    assert _mixed((np.array([2.5]), 7, 0.25)) == (2.5, 7, 0.25)


def test_views_of_views() -> None:
    a = np.arange(12.0).reshape(3, 4)
    b = np.array([1.0, 2.0, 3.0])
    assert _slices(_Pair(a, b)) == a[1, 2] + 5.0


def test_original_arrays_keep_their_reference_counts() -> None:
    a = np.zeros((2, 3))
    b = np.zeros(3)
    before = (sys.getrefcount(a), sys.getrefcount(b))
    for _ in range(100):
        _write_through(_Pair(a, b), 1.0)
    assert (sys.getrefcount(a), sys.getrefcount(b)) == before
