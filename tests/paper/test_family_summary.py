"""The pre-registered verdict rule of the family study's summary (studies/summarize_family.py;
docs/reproduction.md, "Verdict rule"), on hand-made claim tests."""

from __future__ import annotations

from types import ModuleType
from typing import Any

import pytest

from _support.scripts import load_script


@pytest.fixture(scope="module")
def summary() -> ModuleType:
    return load_script("studies/summarize_family.py")


def _claims(summary: ModuleType, holds: dict[str, set[str]]) -> dict[str, Any]:
    """Claim tests for all 11 layouts: claim ``k`` holds exactly on ``holds[k]``."""
    return {
        lay: {k: lay in holds.get(k, set()) for k in ("C1", "C2", "C3")} for lay in summary.LAYOUTS
    }


def test_the_rule_on_its_boundaries(summary: ModuleType) -> None:
    layouts = list(summary.LAYOUTS)
    assert len(layouts) == 11 and layouts[0] == "default"
    nine_with_default = set(layouts[:9])
    nine_without = set(layouts[1:10])
    rule = summary.verdict(
        _claims(summary, {"C1": nine_with_default, "C2": nine_without, "C3": set(layouts[:2])}),
        [],
    )
    assert rule["C1"] == "reproduced (9 of 11)"
    assert rule["C2"].startswith("layout-dependent (9 of 11: variant-never-wall, ")
    assert rule["C3"] == "not reproduced (2 of 11)"
    rule = summary.verdict(
        _claims(summary, {"C1": set(layouts), "C2": set(layouts[:3]), "C3": set(layouts[:8])}), []
    )
    assert rule["C1"] == "reproduced (11 of 11)"
    assert (
        rule["C2"]
        == "layout-dependent (3 of 11: default, variant-never-wall, variant-corridor-start)"
    )
    assert rule["C3"].startswith("layout-dependent (8 of 11: ")


def test_no_verdict_while_a_layout_is_pending(summary: ModuleType) -> None:
    claims = _claims(summary, {"C1": set(summary.LAYOUTS)})
    del claims["seed-7"]
    rule = summary.verdict(claims, ["seed-7"])
    decided = "whatever the 1 pending give)"
    assert rule == {
        "C1": f"pending (10 of 10 finished layouts so far; reproduced {decided}",
        "C2": f"pending (0 of 10 finished layouts so far; not reproduced {decided}",
        "C3": f"pending (0 of 10 finished layouts so far; not reproduced {decided}",
    }


def test_a_pending_verdict_says_when_it_is_already_decided(summary: ModuleType) -> None:
    layouts = list(summary.LAYOUTS)
    claims = _claims(summary, {"C1": set(layouts[:9]), "C3": {"seed-0"}})
    for lay in layouts[9:]:
        del claims[lay]
    rule = summary.verdict(claims, layouts[9:])
    assert (
        rule["C1"]
        == "pending (9 of 9 finished layouts so far; reproduced whatever the 2 pending give)"
    )
    assert (
        rule["C2"]
        == "pending (0 of 9 finished layouts so far; not reproduced whatever the 2 pending give)"
    )
    assert rule["C3"] == "pending (1 of 9 finished layouts so far)"
