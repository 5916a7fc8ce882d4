"""Printing the Table 5 audit: the verdict table, the certificates and the distributions."""

from __future__ import annotations

import json
import time
from collections.abc import Sequence

from sgeval._validation import check_choice
from sgeval.audit.bounds import ZONE_AMPLITUDES
from sgeval.audit.table5 import AuditResult, AuditSettings, audit_table5

__all__ = ["format_audit", "results_json", "run_audit_command"]

_ZONES = ("small", "medium", "large")
_MARK = {True: "yes", False: "NO", None: "open"}


def _mark(res: AuditResult) -> str:
    return "open*" if res.feasible is None and res.strict_certificate else _MARK[res.feasible]


def _label(result: AuditResult) -> tuple[str, str]:
    r = result.reading
    reading = " ".join(f"{k}={r[k]}" for k in ("A15", "A2", "A1", "A16", "A6") if k in r)
    assumptions = "any" if r.get("A15") == "EP" else result.assumptions
    return reading, assumptions


def format_audit(results: Sequence[AuditResult], settings: AuditSettings | None = None) -> str:
    """The human-readable audit: one verdict row per reading, then one line per case
    with its certificate (infeasible) or the distribution it implies (feasible).

    "yes": some distribution reproduces the three rows of the zone; "NO": none does
    (certificate below); "open": undecided on the finest grid solved; "open*": undecided,
    but none does if no input leaves the physical bounds.
    """
    s = AuditSettings() if settings is None else settings
    rows: dict[tuple[str, str], dict[str, AuditResult]] = {}
    for res in results:
        rows.setdefault(_label(res), {})[res.zone] = res
    head = (
        f"Table 5 audit: does one error distribution give all three rows? |D| <= "
        f"{s.error_bound:g} A (outliers <= {100 * s.outlier_share:g}%), dG {s.dg_domain}, "
        f"tolerance +-{s.tolerance:g}"
        + ("" if s.min_inputs is None else f", std ddof 0 or 1 (n >= {s.min_inputs})")
    )
    width = max(len(k[0]) for k in rows) if rows else 10
    lines = [head, "", f"{'reading':<{width}}  {'ES, ET':<8}  small  medium  large"]
    lines.append("-" * len(lines[-1]))
    for (reading, assumptions), by_zone in rows.items():
        marks = [_mark(by_zone[z]) if z in by_zone else "-" for z in _ZONES]
        lines.append(
            f"{reading:<{width}}  {assumptions:<8}  {marks[0]:<5}  {marks[1]:<6}  {marks[2]}"
        )
    lines += ["", "Certificates (NO) and implied distributions (yes):"]
    seen: set[tuple[str, str, str]] = set()
    for res in results:
        reading, assumptions = _label(res)
        key = (reading, assumptions, res.zone)
        if key in seen:
            continue
        seen.add(key)
        where = f"{reading} [{assumptions}] {res.zone}:"
        if res.certificate is not None:
            lines.append(f"{where} {res.certificate['inequality']}")
        elif res.distribution is not None:
            d = res.distribution
            lo, hi = d["mean_abs_D_range"]
            lines.append(
                f"{where} e.g. mean |D| = {d['mean_abs_D']:.3f} on |D| in "
                f"[{d['support_abs_D'][0]:.3f}, {d['support_abs_D'][1]:.3f}]; any solution "
                f"has mean |D| in [{lo:.3f}, {hi:.3f}]: {d['explanation']}"
            )
        elif res.strict_certificate is not None:
            ineq = res.strict_certificate["inequality"]
            lines.append(f"{where} open with outliers; without them: {ineq}")
        else:
            lines.append(f"{where} undecided on {res.cells} cells")
    return "\n".join(lines)


def results_json(results: Sequence[AuditResult]) -> str:
    """The JSON list of ``sgeval audit table5 --json``."""
    return json.dumps([r.to_dict() for r in results], indent=1, allow_nan=False)


def run_audit_command(*, json_output: bool = False, zones: Sequence[str] | None = None) -> int:
    """``sgeval audit table5``: print the audit (of ``zones``, default all three); returns
    the exit status 0.

    Raises:
        ConfigError: a zone that is not ``small``, ``medium`` or ``large``.
    """
    t0 = time.perf_counter()
    chosen = tuple(ZONE_AMPLITUDES) if zones is None else tuple(zones)
    for zone in chosen:
        check_choice("zone", zone, tuple(ZONE_AMPLITUDES))
    results = audit_table5(zones=chosen)
    if json_output:
        print(results_json(results))
    else:
        print(format_audit(results))
        print(f"\n{len(results)} cases in {time.perf_counter() - t0:.1f} s")
    return 0
