"""Is the paper's Table 5 internally consistent? A linear-programming audit.

**The question.** In a vibration zone the three methods evaluate the same inputs through
the same predictor: the inputs, the forecasts, the errors ``D``, the trend ``dG`` and the
indices ``ES`` (Eq. 1) and ``ET`` (Eq. 7) do not depend on the method. Table 5's six
numbers per zone are then six moments of *one* distribution ``mu`` over
``x = (|D|, sign(D) dG, ES ET)``: the mean and the mean square of each method's
evaluation ``h_m(x)`` (``E`` by Eq. 9, or ``EP`` under A15 = EP). Does any ``mu`` on the
physical domain (:mod:`sgeval.audit.bounds`) give all six within the rounding of the
printed digits?

**The LP.** The ``(|D|, g)`` plane is cut into cells ``Q_j`` on which
:mod:`sgeval.audit.cells` bounds each method's ``EP``; ``(ES ET)^(1/3)`` enters through
the moment cone of :mod:`sgeval.audit.lp`. For any ``mu`` the moments lie between sums
of the cells' lower and upper bounds weighted by ``mu``'s masses, so if no weights reach
the table's intervals (the *outer* LP, which also allows ``outlier_share`` of the mass
anywhere) no distribution at all reproduces the table: the relaxation is a proof. Its
Farkas multipliers ``lambda_k`` give ``sum_k lambda_k g_k(x) <= C`` on the whole domain
(recomputed exactly from the cells' bounds, after rounding the multipliers) while the
table's intervals force ``sum_k lambda_k E[g_k] >= B > C``. The *inner* LP puts point
masses at one point of each cell with exact values; a solution of it is an explicit
distribution, so feasibility is proved too. When the outer LP is feasible and the inner
is not, the grid is refined; a case still open after ``max_refinements`` is reported
undecided (``None``). The previous and prototype rows are tried alone first.

**The numbers.** Means within ``+-tolerance``; standard deviations within
``+-tolerance`` of the printed value, read as the population std or, since the paper
does not say, as the sample std of at least ``min_inputs`` inputs (then the population
std may be lower by the factor ``sqrt(1 - 1/min_inputs)``). The mean square
``E[h^2] = std^2 + mean^2`` is bounded by the corners of that box.
"""

from __future__ import annotations

import copy
import functools
import itertools
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

import sgeval.audit.cells as cells
import sgeval.audit.lp as lp
from sgeval._validation import check_choice, check_int, check_positive
from sgeval.audit.bounds import ZONE_AMPLITUDES, dg_band, dg_box, magnitude_range
from sgeval.errors import ConfigError, describe
from sgeval.evaluators import METHODS
from sgeval.evaluators.constants import (
    REGISTER,
    PreviousConstants,
    ProposedConstants,
    PrototypeConstants,
    apply_reading,
)
from sgeval.paper.published import PAPER_RESULTS

__all__ = [
    "ASSUMPTIONS",
    "AUDIT_IDS",
    "METHODS",
    "MOMENTS",
    "AuditResult",
    "AuditSettings",
    "audit_case",
    "audit_readings",
    "audit_table5",
    "moment_bounds",
]

FloatArray = NDArray[np.float64]
#: The six moments per zone, in the LP's row order.
MOMENTS = tuple(f"{m}.{k}" for m in METHODS for k in ("mean", "sq"))
#: ``"ES=ET=1"`` (continuous i.i.d. input) or ``"free"`` (the ranges of Eqs. 1-3, 7-8).
ASSUMPTIONS = ("ES=ET=1", "free")
#: Register ids the audit varies, and their readings.
AUDIT_IDS: dict[str, tuple[str, ...]] = {
    "A15": ("E", "EP"),
    "A2": tuple(REGISTER["A2"].readings),
    "A1": tuple(REGISTER["A1"].readings),
    "A16": tuple(REGISTER["A16"].readings),
    "A6": tuple(REGISTER["A6"].readings),
}
_INFEASIBLE_V = 1e-9  # total violation above which the outer LP is infeasible


@dataclass(frozen=True)
class AuditSettings:
    """How the audit reads the table and how fine its grid is."""

    tolerance: float = 5e-5
    """Half a unit of the last printed digit: the table's means and stds are rounded to
    four decimals; > 0."""
    min_inputs: int | None = 100
    """If an int (>= 2), a printed std may be the sample std (ddof 1) of at least this
    many inputs (one action gives 100); None reads every std as the population std."""
    error_bound: float = 2.25
    """``|D| <= error_bound * A`` in a zone of amplitude ``A``: 2 is a forecast within the
    range of the inputs, the rest an allowance for the forecast overshooting it; > 0."""
    dg_domain: Literal["band", "box"] = "band"
    """Domain of ``g = sign(D) dG``: ``"band"``, the steady state of a full Eq. 12
    window (``g`` within ``2/(b+1) [|D| - Dmax, |D| + Dmax]``), or ``"box"``,
    ``|g| <= 4 Dmax / 3``, which also covers the first ``b - 1`` errors of the stream."""
    et_min: float = 0.0
    """Lowest ``ET`` under the ``"free"`` assumptions, in [0, 1]; 0 allows any number of
    repeated inputs (Eq. 8)."""
    grid: int = 24
    """Cells along ``|D|`` (uniform, plus finer cells around every bump's centre) and,
    halved, along ``g`` and ``(ES ET)^(1/3)``; >= 4."""
    outlier_share: float = 0.01
    """Share of a zone's inputs, in [0, 1), that may lie outside these bounds with any
    evaluation at all (a large SVR ``C`` breaks the error bound on up to 0.6% of the
    inputs, ``docs/audit_table5.md``); only certificates allow for it, a feasible verdict
    is a distribution inside the bounds."""
    max_refinements: int = 2
    """How often an undecided case is re-solved on a finer grid (twice the cells along
    ``|D|``, and every second time along ``g`` and ``ES ET``); >= 0."""
    max_cells: int = 4_000
    """A refinement that would exceed this many cells is not solved (the case stays
    undecided): it keeps the whole audit within a minute; >= 1."""

    def __post_init__(self) -> None:
        check_positive("tolerance", self.tolerance)
        if self.min_inputs is not None:
            check_int("min_inputs", self.min_inputs, minimum=2)
        check_positive("error_bound", self.error_bound)
        check_choice("dg_domain", self.dg_domain, ("band", "box"))
        if not (isinstance(self.et_min, int | float) and 0.0 <= self.et_min <= 1.0):
            raise ConfigError(f"et_min must be a number in [0, 1], got {describe(self.et_min)}")
        check_int("grid", self.grid, minimum=4)
        if not (isinstance(self.outlier_share, int | float) and 0.0 <= self.outlier_share < 1.0):
            raise ConfigError(
                f"outlier_share must be a number in [0, 1), got {describe(self.outlier_share)}"
            )
        check_int("max_refinements", self.max_refinements, minimum=0)
        check_int("max_cells", self.max_cells, minimum=1)


@dataclass
class AuditResult:
    """The verdict on one (reading, assumptions, zone)."""

    reading: dict[str, str]
    """Register id -> reading, only the ids that change this case's LP."""
    assumptions: str
    """One of :data:`ASSUMPTIONS`."""
    zone: str
    """``"small"``, ``"medium"`` or ``"large"``."""
    feasible: bool | None
    """True: a distribution reproduces the rows; False: none does; None: undecided."""
    certificate: dict[str, Any] | None = None
    """When infeasible: multipliers, the pointwise bound ``C`` and the table's bound ``B``."""
    distribution: dict[str, Any] | None = None
    """When feasible: an explicit distribution and what it implies."""
    strict_certificate: dict[str, Any] | None = None
    """When undecided: a certificate that holds if no input leaves the bounds (no
    outliers), if there is one."""
    cells: int = 0
    """Cells of the final grid."""
    info: dict[str, Any] = field(default_factory=dict)
    """The bounds used (``Dmax``, ranges of ``g`` and ``ES ET``)."""

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of ``sgeval audit table5 --json``."""
        out: dict[str, Any] = {
            "reading": dict(self.reading),
            "assumptions": self.assumptions,
            "zone": self.zone,
            "feasible": self.feasible,
        }
        if self.certificate is not None:
            out["certificate"] = self.certificate
        if self.distribution is not None:
            out["distribution"] = self.distribution
        if self.strict_certificate is not None:
            out["certificate_without_outliers"] = self.strict_certificate
        out["cells"] = self.cells
        out["bounds"] = self.info
        return out


# -- the table's numbers as moment intervals ---------------------------------------------
def moment_bounds(
    table: Mapping[str, Any], zone: str, settings: AuditSettings
) -> tuple[FloatArray, FloatArray]:
    """``(L, U)``, shape ``(6,)``: intervals of the moments :data:`MOMENTS` in a zone.

    Args:
        table: ``{method: {zone: {"mean": m, "std": s}}}`` (the form of
            ``PAPER_RESULTS["table5"]``).
    """
    t = settings.tolerance
    shrink = 1.0 if settings.min_inputs is None else math.sqrt(1.0 - 1.0 / settings.min_inputs)
    lo, hi = [], []
    for m in METHODS:
        try:
            mean = float(table[m][zone]["mean"])
            std = float(table[m][zone]["std"])
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"table needs a mean and a std for {m!r} in {zone!r}") from exc
        if not (math.isfinite(mean) and math.isfinite(std) and std >= 0):
            raise ConfigError(f"table[{m!r}][{zone!r}] must be finite with std >= 0")
        m_lo, m_hi = max(mean - t, 0.0), mean + t
        s_lo, s_hi = max(std - t, 0.0) * shrink, std + t
        lo += [m_lo, s_lo**2 + m_lo**2]
        hi += [m_hi, s_hi**2 + m_hi**2]
    return np.array(lo), np.array(hi)


# -- the grid ---------------------------------------------------------------------------
@dataclass(frozen=True)
class _Case:
    zone: str
    assumptions: str
    average: str
    prev: PreviousConstants
    proto: PrototypeConstants
    prop: ProposedConstants


@dataclass
class _Grid:
    outer: lp.CellValues  # r bounds per cell
    inner: lp.CellValues  # r at one point of each cell
    a: FloatArray  # (2, J) the cells' |D| ranges
    coords: FloatArray  # (2, J) the points: |D|, g
    info: dict[str, Any]


def _edges(lo: float, hi: float, n: int, features: Iterable[tuple[float, float]]) -> FloatArray:
    pts = [np.linspace(lo, hi, n + 1)]
    for centre, width in features:
        pts.append(centre + width * np.linspace(-4.0, 4.0, 17))
    e = np.unique(np.clip(np.concatenate(pts), lo, hi))
    keep = np.concatenate(([True], np.diff(e) > 1e-9 * max(1.0, hi - lo)))
    e = e[keep]
    e[-1] = hi
    return e


def _r(ep: FloatArray, average: str) -> FloatArray:
    # Eq. 9 is E = c * EP^(1/3) with c = (ES ET)^(1/3); A15 = EP averages EP itself
    return ep if average == "EP" else np.cbrt(ep)


def _build_grid(
    case: _Case, settings: AuditSettings, level: int, methods: tuple[str, ...] = METHODS
) -> _Grid:
    A = ZONE_AMPLITUDES[case.zone]
    d_max = settings.error_bound * A
    # the two-method LP has no g axis, so it affords four times the cells along |D|
    scale = 1 if "proposed" in methods else 4
    n = scale * settings.grid * 2**level  # along |D|; g refines every second level
    n_slow = settings.grid * 2 ** (level // 2)
    a_feat = [(case.proto.pC, case.proto.mC), (case.proto.pF, 1.0 / case.proto.mF)]
    if "proposed" in methods:
        a_feat.append((case.prop.pC1, case.prop.mC1))
    a_edges = _edges(0.0, d_max, n, a_feat)
    k = dg_band(case.prop.b)
    g_abs = dg_box(d_max) if settings.dg_domain == "box" else k * 2.0 * d_max
    g_feat = [(s * case.prop.pC2, case.prop.mC2) for s in (-1.0, 1.0)] + [(0.0, case.prop.mC2)]
    g_edges = _edges(-g_abs, g_abs, max(n_slow // 2, 4), g_feat)
    if "proposed" not in methods:
        g_edges = np.array([0.0, 0.0])
    a0, a1 = a_edges[:-1], a_edges[1:]
    g0, g1 = g_edges[:-1], g_edges[1:]
    mesh_a, mesh_g = np.meshgrid(np.arange(a0.size), np.arange(g0.size), indexing="ij")
    ia, ig = mesh_a.ravel(), mesh_g.ravel()
    if settings.dg_domain == "band":  # keep the rectangles that meet the band
        meet = (g1[ig] >= k * (a0[ia] - d_max)) & (g0[ig] <= k * (a1[ia] + d_max))
        ia, ig = ia[meet], ig[meet]
    A0, A1, G0, G1 = a0[ia], a1[ia], g0[ig], g1[ig]
    free = case.average == "E" and case.assumptions == "free"
    if free:
        es_lo, es_hi = magnitude_range(A, case.prev)
        c_lo, c_hi = float(np.cbrt(es_lo * settings.et_min)), float(np.cbrt(es_hi))
    else:
        es_lo = es_hi = c_lo = c_hi = 1.0
    # the cell's point: its centre, g moved into the band where the centre lies outside
    am, gm = (A0 + A1) / 2, (G0 + G1) / 2
    if settings.dg_domain == "band":
        gm = np.clip(gm, k * (am - d_max), k * (am + d_max))
    ints = {
        "previous": cells.ep_previous(A0, A1, case.prev),
        "prototype": cells.ep_prototype(A0, A1, case.proto),
    }
    if "proposed" in methods:
        ints["proposed"] = cells.ep_proposed(A0, A1, G0, G1, case.prop)
    consts: dict[str, cells.Constants] = {
        "previous": case.prev,
        "prototype": case.proto,
        "proposed": case.prop,
    }
    r_lo = np.array([_r(ints[m][0], case.average) for m in methods])
    r_hi = np.array([_r(ints[m][1], case.average) for m in methods])
    r_pt = np.array([_r(cells.ep_points(m, am, gm, consts[m]), case.average) for m in methods])
    info = {
        "amplitude": A,
        "d_max": d_max,
        "g_domain": settings.dg_domain,
        "g_abs_max": g_abs,
        "ES_range": [es_lo, es_hi] if free else None,
        "ESET_range": [c_lo**3, c_hi**3],
    }
    return _Grid(
        lp.CellValues(r_lo, r_hi, c_lo, c_hi),
        lp.CellValues(r_pt, r_pt, c_lo, c_hi),
        np.array([A0, A1]),
        np.array([am, gm]),
        info,
    )


# -- certificates and distributions ------------------------------------------------------
def _certificate(
    v: lp.CellValues, L: FloatArray, U: FloatArray, names: tuple[str, ...], cap: float
) -> dict[str, Any] | None:
    """Farkas multipliers, rounded for print and verified again on every cell and ``c``.

    Inside the bounds ``sum lambda g(x) <= C`` (:func:`lp.pointwise_max`); an outlier has
    at most ``C_out`` (its moments anywhere in ``[0, max]``); so every distribution with
    at most ``cap`` outliers has ``sum lambda E[g] <= C + cap * max(C_out - C, 0)``.
    """
    top = np.where(np.arange(L.size) % 2 == 0, v.c_hi, v.c_hi**2)
    for n in (9, 33):
        raw = lp.farkas(lp.with_outliers(lp.columns(v, n=n), v), L, U, cap)
        if raw is None:
            return None
        raw = raw / np.max(np.abs(raw))
        for digits in (4, 6, 9, None):
            lam = raw if digits is None else np.round(raw, digits)
            pos, neg = np.maximum(lam, 0.0), np.maximum(-lam, 0.0)
            C = lp.pointwise_max(lam, v)  # sum lambda g(x) <= C inside the bounds
            C_out = float(pos @ top)  # and <= C_out outside them
            bound = C + cap * max(C_out - C, 0.0)
            B = float(pos @ L - neg @ U)  # the table forces sum lambda E[g] >= B
            if bound + 1e-12 < B:
                return {
                    "multipliers": {names[k]: float(x) for k, x in enumerate(lam) if x != 0},
                    "pointwise_max": C,
                    "outlier_max": C_out,
                    "outlier_share": cap,
                    "mean_max": bound,
                    "table_min": B,
                    "gap": B - bound,
                    "inequality": _inequality(lam, C, bound, B, names),
                    "verified": True,
                }
    return None


def _inequality(lam: FloatArray, C: float, bound: float, B: float, names: tuple[str, ...]) -> str:
    terms = []
    for k, v in enumerate(lam):
        if v == 0:
            continue
        m, kind = names[k].split(".")
        name = f"E[{m}]" if kind == "mean" else f"E[{m}^2]"
        terms.append(f"{'-' if v < 0 else '+'} {abs(v):.6g} {name}")
    lhs = " ".join(terms).lstrip("+ ")
    head = f"{lhs} <= {C:.6f} for every input within the bounds"
    if bound != C:
        head += f", so its mean is <= {bound:.6f} with the outliers"
    return f"{head}, but the table needs >= {B:.6f}"


def _distribution(
    sol: Any,
    inner: lp.Columns,
    outer: lp.Columns,
    grid: _Grid,
    L: FloatArray,
    U: FloatArray,
    assumptions: str,
    names: tuple[str, ...],
    span: list[float] | None,
) -> dict[str, Any]:
    A = grid.info["amplitude"]
    q = sol.q / sol.q.sum()
    keep = q > 1e-9
    cell, c, mass = inner.cell[keep], inner.c[keep], q[keep]
    a, g = grid.coords[:, cell]
    mean_a = float(mass @ a)
    rng = span if span is not None else lp.span(outer, L, U, grid.a[0], grid.a[1])
    order = np.argsort(-mass)[:8]
    low_c = float(mass[c < 0.99 ** (1 / 3)].sum())
    return {
        "mean_abs_D": mean_a,
        "mean_abs_D_over_A": mean_a / A,
        "support_abs_D": [float(a.min()), float(a.max())],
        "mean_abs_D_range": rng,
        "mass_with_ESET_below_0.99": low_c,
        "atoms": [
            {
                "abs_D": float(a[i]),
                "sign_D_dG": float(g[i]),
                "ESET": float(c[i] ** 3),
                "mass": float(mass[i]),
            }
            for i in order
        ],
        "moments": {name: float(x) for name, x in zip(names, inner.lo @ q, strict=True)},
        "explanation": _explain(rng[0] / A, rng[1] / A, low_c, assumptions),
    }


def _explain(lo: float, hi: float, low_eset: float, assumptions: str) -> str:
    if hi < 0.3:
        text = (
            "errors well below the amplitude (mean |D| <= 0.3 A): a predictor that "
            "tracks the signal, e.g. A14 = per-action, where the SVR's mean |D| is "
            "0.09-0.16 A"
        )
    elif lo > 0.65:
        text = (
            "errors above those of a forecast at the mean of i.i.d. input (A/2): a "
            "forecast that lags or overshoots the input"
        )
    elif lo <= 0.55 and hi >= 0.5:
        text = (
            "errors like i.i.d. input (A14 = iid) against the SVR, whose mean |D| is "
            "0.52-0.55 A (A/2 for a forecast of 0)"
        )
    else:
        text = (
            f"mean |D| between {lo:.2f} A and {hi:.2f} A, between a tracking predictor "
            "(A14 = per-action) and i.i.d. input"
        )
    if assumptions == "free" and low_eset > 0.01:
        text += (
            f"; and ES*ET < 0.99 on {100 * low_eset:.0f}% of the inputs (repeated "
            "inputs, Eq. 8, or a mean input above the habituation midpoint, Eq. 1)"
        )
    return text


def _solve_subset(
    case: _Case,
    L: FloatArray,
    U: FloatArray,
    settings: AuditSettings,
    methods: tuple[str, ...],
    span: list[float] | None = None,
) -> dict[str, Any]:
    rows = [i for i, name in enumerate(MOMENTS) if name.split(".")[0] in methods]
    names = tuple(MOMENTS[i] for i in rows)
    L, U = L[rows], U[rows]
    J, info = 0, {}
    for level in range(settings.max_refinements + 1):
        grid = _build_grid(case, settings, level, methods)
        if level > 0 and grid.a.shape[1] > settings.max_cells:
            break
        J, info = grid.a.shape[1], grid.info
        outer = lp.columns(grid.outer)
        cap = settings.outlier_share
        res = lp.phase1(lp.with_outliers(outer, grid.outer), L, U, cap)
        if res.fun > _INFEASIBLE_V:
            cert = _certificate(grid.outer, L, U, names, cap)
            if cert is not None:
                return {"feasible": False, "certificate": cert, "cells": J, "info": info}
            continue
        inner = lp.columns(grid.inner, inner=True)
        sol = lp.phase1(inner, L, U)
        if sol.fun <= 1e-10:
            dist = _distribution(sol, inner, outer, grid, L, U, case.assumptions, names, span)
            return {"feasible": True, "distribution": dist, "cells": J, "info": info}
    return {"feasible": None, "cells": J, "info": info}


@functools.lru_cache(maxsize=256)
def _pair(
    case: _Case, settings: AuditSettings, L: tuple[float, ...], U: tuple[float, ...]
) -> dict[str, Any]:
    """The previous and prototype rows alone (shared by every reading of A1 and A2). Its
    grid has no g axis, so it affords two more refinements."""
    finer = replace(settings, max_refinements=settings.max_refinements + 2)
    return _solve_subset(case, np.array(L), np.array(U), finer, ("previous", "prototype"))


def _solve(case: _Case, L: FloatArray, U: FloatArray, settings: AuditSettings) -> dict[str, Any]:
    """The previous and prototype rows alone first (no g axis, finer, and a certificate
    that needs no Eq. 14-15), then all three rows."""
    pair = copy.deepcopy(
        _pair(replace(case, prop=ProposedConstants()), settings, tuple(L), tuple(U))
    )
    if pair["feasible"] is False:
        return pair
    # mean |D| is bounded over the pair's solutions (a superset of the triple's): cheaper
    span = pair["distribution"]["mean_abs_D_range"] if pair["feasible"] else None
    out = _solve_subset(case, L, U, settings, METHODS, span)
    if out["feasible"] is None and settings.outlier_share > 0:
        # open with outliers: are the previous and prototype rows infeasible when every
        # input keeps to the bounds? (the pair only: the three-row LP costs too much here)
        strict = _pair(
            replace(case, prop=ProposedConstants()),
            replace(settings, outlier_share=0.0),
            tuple(L),
            tuple(U),
        )
        if strict["feasible"] is False:
            out["strict_certificate"] = strict["certificate"]
    return out


# -- the cases --------------------------------------------------------------------------
def _constants(reading: Mapping[str, str]) -> tuple[Any, Any, Any]:
    out = []
    for cls in (PreviousConstants, PrototypeConstants, ProposedConstants):
        c: Any = cls()
        for rid in ("A1", "A2", "A6", "A16"):
            c = apply_reading(c, rid, reading.get(rid, REGISTER[rid].default))
        out.append(c)
    return out[0], out[1], out[2]


def audit_readings() -> list[tuple[dict[str, str], str]]:
    """Every (reading, assumptions) pair the audit solves, in the order it prints them.

    A6 changes only ``ES``, so it is varied only under A15 = E with free ``ES``; under
    A15 = EP neither ``ES`` nor ``ET`` enters, so both assumption sets share one LP.
    """
    out = []
    for a15 in AUDIT_IDS["A15"]:
        for assumptions in ASSUMPTIONS:
            a6s = AUDIT_IDS["A6"] if (a15 == "E" and assumptions == "free") else (None,)
            for a2, a1, a16, a6 in itertools.product(
                AUDIT_IDS["A2"], AUDIT_IDS["A1"], AUDIT_IDS["A16"], a6s
            ):
                reading = {"A15": a15, "A2": a2, "A1": a1, "A16": a16}
                if a6 is not None:
                    reading["A6"] = a6
                out.append((reading, assumptions))
    return out


def audit_case(
    reading: Mapping[str, str],
    assumptions: str,
    zone: str,
    *,
    table: Mapping[str, Any] | None = None,
    settings: AuditSettings | None = None,
) -> AuditResult:
    """Decide one case.

    Args:
        reading: register id -> reading for A15 (``"E"``/``"EP"``), A1, A2, A6, A16;
            missing ids take their defaults.
        assumptions: one of :data:`ASSUMPTIONS`.
        zone: ``"small"``, ``"medium"`` or ``"large"``.
        table: ``{method: {zone: {"mean", "std"}}}``; default the paper's Table 5.
        settings: default :class:`AuditSettings`.
    """
    settings = AuditSettings() if settings is None else settings
    check_choice("assumptions", assumptions, ASSUMPTIONS)
    check_choice("zone", zone, tuple(ZONE_AMPLITUDES))
    if not isinstance(reading, Mapping):
        raise ConfigError(f"reading must be a mapping, got {describe(reading)}")
    for rid, value in reading.items():
        if rid not in AUDIT_IDS:
            raise ConfigError(f"reading has an id outside the audit {tuple(AUDIT_IDS)}: {rid!r}")
        check_choice(f"reading[{rid!r}]", value, AUDIT_IDS[rid])
    table = PAPER_RESULTS["table5"] if table is None else table
    L, U = moment_bounds(table, zone, settings)
    prev, proto, prop = _constants(reading)
    case = _Case(zone, assumptions, reading.get("A15", "E"), prev, proto, prop)
    out = _solve(case, L, U, settings)
    return AuditResult(
        reading=dict(reading),
        assumptions=assumptions,
        zone=zone,
        feasible=out["feasible"],
        certificate=out.get("certificate"),
        distribution=out.get("distribution"),
        strict_certificate=out.get("strict_certificate"),
        cells=out["cells"],
        info=out["info"],
    )


def audit_table5(
    *,
    table: Mapping[str, Any] | None = None,
    settings: AuditSettings | None = None,
    zones: Iterable[str] = tuple(ZONE_AMPLITUDES),
) -> list[AuditResult]:
    """Every case of :func:`audit_readings` in every zone (A15 = EP solved once for both
    assumption sets). Deterministic: HiGHS runs single-threaded on the same LPs."""
    zones = tuple(zones)
    results: list[AuditResult] = []
    cache: dict[tuple[Any, ...], AuditResult] = {}
    for reading, assumptions in audit_readings():
        for zone in zones:
            key = (
                tuple(sorted(reading.items())),
                zone,
                assumptions if reading["A15"] == "E" else "-",
            )
            if key not in cache:
                cache[key] = audit_case(reading, assumptions, zone, table=table, settings=settings)
            results.append(replace(cache[key], reading=dict(reading), assumptions=assumptions))
    return results
