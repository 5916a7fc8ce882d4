"""The pre-registered verdict rule of the family study's summary (studies/summarize_family.py;
docs/reproduction.md, "Verdict rule"), on hand-made claim tests; and the committed study's
unit files against the tables of docs/reproduction.md."""

from __future__ import annotations

from types import ModuleType
from typing import Any

import pytest

from _support.scripts import REPO, load_script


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


# -- the committed study against docs/reproduction.md ---------------------------------------

STUDY = REPO / "studies" / "table9_family"
DOC_CLAIMS = ("C1", "C2a", "C2b", "C2", "C3")  # the yes/no columns of the doc's table


def _doc_name(reading: str) -> str:
    """The reading as docs/reproduction.md writes it (``A14=per-action``; folder names
    have ``-`` for ``=``)."""
    return reading if reading == "literal" else reading.replace("-", "=", 1)


def _doc_rows(readings: tuple[str, ...]) -> dict[tuple[str, str], list[str]]:
    """The family table of docs/reproduction.md: (reading as the doc writes it, layout) ->
    its cells, for the study's ``readings``."""
    rows = {}
    names = {_doc_name(r) for r in readings}
    for line in (REPO / "docs" / "reproduction.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 13 and cells[0] in names:
            rows[cells[0], cells[1]] = cells
    return rows


@pytest.fixture(scope="module")
def committed(summary: ModuleType) -> dict[str, tuple[dict[str, Any], list[str]]]:
    """The claim tests of the committed study, by reading in the summary's order."""
    return {r: summary.reading_claims(STUDY, r) for r in summary.READINGS}


def test_the_committed_study_is_complete(
    committed: dict[str, tuple[dict[str, Any], list[str]]],
) -> None:
    for reading, (claims, pending) in committed.items():
        assert pending == [], reading
        assert len(claims) == 11


def test_the_docs_table_is_the_committed_study(
    summary: ModuleType, committed: dict[str, tuple[dict[str, Any], list[str]]]
) -> None:
    """Every claim-test cell of the family table in docs/reproduction.md is what the
    committed unit files give, and the table has a row for every layout of every reading."""
    rows = _doc_rows(summary.READINGS)
    assert len(rows) == len(summary.READINGS) * len(summary.LAYOUTS)
    for reading, (claims, _pending) in committed.items():
        for layout, tests in claims.items():
            cells = rows[_doc_name(reading), layout]
            got = ["yes" if tests[k] else "no" for k in DOC_CLAIMS]
            assert cells[-5:] == got, (reading, layout)
            w = tests["windows"]
            for col, method in zip((2, 3, 4), ("previous", "prototype", "proposed"), strict=True):
                assert cells[col] == f"{w[method][0]:.1f} / {w[method][1]:.1f}", (reading, layout)
                t = tests["totals"][method]
                total = f"{t['mean']:,.0f} +- {t['std']:,.0f}"
                assert cells[col + 3] == total, (reading, layout, method)


def test_the_docs_verdicts_are_the_rule_on_the_committed_study(
    summary: ModuleType, committed: dict[str, tuple[dict[str, Any], list[str]]]
) -> None:
    """The verdict table of docs/reproduction.md ("Verdicts under the pre-registered rule")
    says what :func:`verdict` gives on the committed study, claim by claim and reading by
    reading."""
    text = (REPO / "docs" / "reproduction.md").read_text()
    table = text[text.index("**Verdicts under the pre-registered rule**") :]
    lines = [ln for ln in table.splitlines() if ln.startswith("| C")][:3]
    assert [ln.split("|")[1].strip()[:2] for ln in lines] == ["C1", "C2", "C3"]
    for line in lines:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        claim = cells[0][:2]
        for reading, cell in zip(summary.READINGS, cells[1:], strict=True):
            word, count = summary.verdict(*committed[reading])[claim].split(" (")
            n = count.split(" of ")[0]
            assert cell.startswith(f"**{word}** ({n} of 11"), (claim, reading, cell)
