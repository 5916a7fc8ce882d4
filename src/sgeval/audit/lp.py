"""The linear programs of the Table 5 audit, on cells with a shared factor ``c``.

A method's evaluation is ``x = c * r(a, g)``: ``c = (ES ET)^(1/3)`` is the same for the
three methods (Eq. 9; ``c = 1`` under ``ES = ET = 1`` or A15 = EP) and ``r`` is
``EP^(1/3)`` (or ``EP``) of the error. For the part of a distribution on a cell ``Q_j`` of
``(a, g)``, let ``p = mu(Q_j)``, ``y = int c`` and ``z = int c^2``. Then the cell adds
between ``r_lo y`` and ``r_hi y`` to ``E[x]`` and between ``r_lo^2 z`` and ``r_hi^2 z`` to
``E[x^2]``, and ``(p, y, z)`` lies in the cone over ``{(1, c, c^2): c_lo <= c <= c_hi}``.

* The **outer** LP replaces that cone by the polygon cut by the chord and the tangents
  of ``c^2`` at ``n`` nodes: its vertices are ``(c_lo, c_lo^2)``, the tangents'
  intersections ``((t_i + t_{i+1}) / 2, t_i t_{i+1})`` and ``(c_hi, c_hi^2)``. It holds the
  cone, so its infeasibility is a proof.
* The **inner** LP uses the points ``(t_i, t_i^2)`` themselves: its solutions are
  distributions (point masses at a point of each cell and at ``c = t_i``).

Either way a column is a (cell, vertex) pair with mass ``q >= 0``, and the LP has one
row per moment plus ``sum q = 1``. :func:`with_outliers` adds one more column, capped
at a share ``cap`` of the mass, for inputs outside the physical bounds: its moments
may be anything between 0 and their largest value.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog

__all__ = [
    "CellValues",
    "Columns",
    "columns",
    "farkas",
    "phase1",
    "pointwise_max",
    "span",
    "with_outliers",
]

FloatArray = NDArray[np.float64]


class CellValues(NamedTuple):
    """Bounds of ``r`` per method (rows) and cell (columns), and the range of ``c``."""

    r_lo: FloatArray
    """(M, J) lower bounds of ``r`` on each cell (>= 0)."""
    r_hi: FloatArray
    """(M, J) upper bounds."""
    c_lo: float
    """Lowest ``c`` (>= 0)."""
    c_hi: float
    """Highest ``c``; equal to ``c_lo`` when ``c`` is fixed."""


class Columns(NamedTuple):
    """The LP's columns: moment bounds per (cell, vertex)."""

    lo: FloatArray
    """(2M, J V): lower bounds of the moments (mean, mean square per method)."""
    hi: FloatArray
    """(2M, J V): upper bounds."""
    cell: NDArray[np.int64]
    """(J V,) the cell of each column; -1 for the outlier column."""
    c: FloatArray
    """(J V,) the vertex's ``c``."""


def _vertices(v: CellValues, inner: bool, n: int) -> tuple[FloatArray, FloatArray]:
    if v.c_hi <= v.c_lo:
        return np.array([v.c_lo]), np.array([v.c_lo**2])
    t = np.linspace(v.c_lo, v.c_hi, n)
    if inner:
        return t, t * t
    mid, w = (t[:-1] + t[1:]) / 2, t[:-1] * t[1:]
    return np.concatenate(([v.c_lo], mid, [v.c_hi])), np.concatenate(([v.c_lo**2], w, [v.c_hi**2]))


def columns(v: CellValues, *, inner: bool = False, n: int = 9) -> Columns:
    """The columns of the outer (or inner) LP with ``n`` nodes along ``c``."""
    cv, wv = _vertices(v, inner, n)
    M, J = v.r_lo.shape
    V = cv.size
    lo = np.empty((2 * M, J, V))
    hi = np.empty_like(lo)
    lo[0::2] = v.r_lo[:, :, None] * cv
    hi[0::2] = v.r_hi[:, :, None] * cv
    lo[1::2] = (v.r_lo**2)[:, :, None] * wv
    hi[1::2] = (v.r_hi**2)[:, :, None] * wv
    cell = np.repeat(np.arange(J), V)
    return Columns(lo.reshape(2 * M, J * V), hi.reshape(2 * M, J * V), cell, np.tile(cv, J))


def with_outliers(cols: Columns, v: CellValues) -> Columns:
    """``cols`` and one outlier column: every moment anywhere in ``[0, max]`` (``r <= 1``)."""
    K = cols.lo.shape[0]
    top = np.where(np.arange(K) % 2 == 0, v.c_hi, v.c_hi**2)[:, None]
    return Columns(
        np.hstack([cols.lo, np.zeros((K, 1))]),
        np.hstack([cols.hi, top]),
        np.concatenate([cols.cell, [-1]]),
        np.concatenate([cols.c, [np.nan]]),
    )


def _bounds(cols: Columns, cap: float, extra: int) -> list[tuple[float, float | None]]:
    b: list[tuple[float, float | None]] = [(0.0, cap if c < 0 else None) for c in cols.cell]
    return b + [(0.0, None)] * extra


def phase1(cols: Columns, L: FloatArray, U: FloatArray, cap: float = 0.0) -> Any:
    """``min sum(s)`` s.t. ``lo q - s+ <= U``, ``hi q + s- >= L``, ``sum q = 1``, all >= 0,
    the outlier column's ``q <= cap``.

    Always feasible; ``fun > 0`` iff no ``q`` reaches every moment interval.
    """
    K, N = cols.lo.shape
    eye, zero = np.eye(K), np.zeros((K, K))
    A_ub = np.block([[cols.lo, -eye, zero], [-cols.hi, zero, -eye]])
    A_eq = np.concatenate([np.ones(N), np.zeros(2 * K)])[None, :]
    cost = np.concatenate([np.zeros(N), np.ones(2 * K)])
    res = linprog(
        cost,
        A_ub=A_ub,
        b_ub=np.concatenate([U, -L]),
        A_eq=A_eq,
        b_eq=[1.0],
        bounds=_bounds(cols, cap, 2 * K),
        method="highs",
    )
    if res.status != 0:  # pragma: no cover - phase 1 is always feasible and bounded
        raise RuntimeError(f"HiGHS failed on the phase-1 LP: {res.message}")
    res.q = np.clip(res.x[:N], 0.0, None)
    return res


def span(
    cols: Columns, L: FloatArray, U: FloatArray, a_lo: FloatArray, a_hi: FloatArray
) -> list[float]:
    """``[min, max]`` of ``E|D|`` over the LP's solutions (``a_lo``, ``a_hi`` per cell;
    no outlier column)."""
    N = cols.lo.shape[1]
    A_ub = np.vstack([cols.lo, -cols.hi])
    b_ub = np.concatenate([U, -L])
    out = []
    for sign, a in ((1.0, a_lo), (-1.0, a_hi)):
        r = linprog(
            sign * a[cols.cell],
            A_ub=A_ub,
            b_ub=b_ub,
            A_eq=np.ones((1, N)),
            b_eq=[1.0],
            bounds=(0, None),
            method="highs",
        )
        out.append(float(sign * r.fun) if r.status == 0 else float("nan"))
    return out


def farkas(cols: Columns, L: FloatArray, U: FloatArray, cap: float = 0.0) -> FloatArray | None:
    """Multipliers separating the table from the columns by the widest margin.

    ``max lam+ . L - lam- . U - t - cap u`` s.t. ``lam+ . hi - lam- . lo <= t`` for every
    column (``<= t + u`` for the outlier column), ``u >= 0`` and ``sum(lam+ + lam-) = 1``:
    the dual of :func:`phase1`'s constraints. A positive optimum is a Farkas certificate
    of the outer LP; the L1 normalisation makes the optimum a vertex with few non-zero
    multipliers.
    """
    K, N = cols.lo.shape
    wild = (cols.cell < 0).astype(float)[:, None]
    A_ub = np.hstack([cols.hi.T, -cols.lo.T, -np.ones((N, 1)), -wild])
    cost = -np.concatenate([L, -U, [-1.0, -cap]])
    A_eq = np.concatenate([np.ones(2 * K), [0.0, 0.0]])[None, :]
    bounds = [(0, None)] * (2 * K) + [(None, None), (0, None)]
    res = linprog(
        cost, A_ub=A_ub, b_ub=np.zeros(N), A_eq=A_eq, b_eq=[1.0], bounds=bounds, method="highs"
    )
    if res.status != 0 or -res.fun <= 0:
        return None
    return np.asarray(res.x[:K] - res.x[K : 2 * K])


def pointwise_max(lam: FloatArray, v: CellValues) -> float:
    """An upper bound of ``sum_k lam_k g_k(x)`` over the whole domain, computed afresh.

    On a cell, ``sum_k lam_k g_k = c alpha + c^2 beta`` with ``alpha <= alpha_hi`` and
    ``beta <= beta_hi`` (from the signs of ``lam`` and ``r >= 0``); the quadratic in ``c``
    is then maximised exactly over ``[c_lo, c_hi]`` (ends and vertex).
    """
    pos, neg = np.maximum(lam, 0.0), np.maximum(-lam, 0.0)
    alpha = pos[0::2] @ v.r_hi - neg[0::2] @ v.r_lo
    beta = pos[1::2] @ v.r_hi**2 - neg[1::2] @ v.r_lo**2
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = np.where(beta < 0, -alpha / (2 * beta), v.c_lo)
    cands = [
        np.clip(vertex, v.c_lo, v.c_hi),
        np.full_like(alpha, v.c_lo),
        np.full_like(alpha, v.c_hi),
    ]
    return float(np.max(np.maximum.reduce([c * alpha + c * c * beta for c in cands])))
