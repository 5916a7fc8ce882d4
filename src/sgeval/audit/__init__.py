"""Audits of the paper's published numbers.

:func:`audit_table5` decides, by linear programming, whether any distribution of the
prediction error reproduces Table 5's three rows at once (``sgeval audit table5``;
``docs/audit_table5.md``).
"""

from sgeval.audit.bounds import ZONE_AMPLITUDES, magnitude_range, measure_error_bounds
from sgeval.audit.report import format_audit, results_json, run_audit_command
from sgeval.audit.table5 import (
    ASSUMPTIONS,
    AUDIT_IDS,
    MOMENTS,
    AuditResult,
    AuditSettings,
    audit_case,
    audit_readings,
    audit_table5,
    moment_bounds,
)

__all__ = [
    "ASSUMPTIONS",
    "AUDIT_IDS",
    "MOMENTS",
    "ZONE_AMPLITUDES",
    "AuditResult",
    "AuditSettings",
    "audit_case",
    "audit_readings",
    "audit_table5",
    "format_audit",
    "magnitude_range",
    "measure_error_bounds",
    "moment_bounds",
    "results_json",
    "run_audit_command",
]
