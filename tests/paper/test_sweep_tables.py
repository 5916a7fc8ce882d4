"""sweep.md against the paper: the gap and claim columns of the docs' sensitivity tables."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

from _support.paper_configs import tiny9
from sgeval.paper import PAPER_RESULTS, SweepConfig, run_experiment
from sgeval.paper.tables import sweep_paper_rows


def _point(label: str, experiment: str, stats: dict) -> dict:
    return {"option_set": label, "readings": {"A1": label}, experiment: stats}


def test_table5_gaps_and_claims_known_answer() -> None:
    exact = copy.deepcopy(PAPER_RESULTS["table5"])
    shifted = copy.deepcopy(exact)
    for per_vib in shifted.values():
        for cell in per_vib.values():
            cell["mean"] += 0.01
            cell["std"] -= 0.02
    shifted["prototype"]["medium"]["mean"] = 0.0  # medium below small for the prototype
    sweep = {
        "experiment": "table5",
        "grid": {"A1": ["x", "y"]},
        "points": [_point("x", "table5", exact), _point("y", "table5", shifted)],
    }
    x, y = sweep_paper_rows(sweep)
    assert x == {
        "option_set": "x",
        "A1": "x",
        "gap_means": 0.0,
        "gap_stds": 0.0,
        "medium_above_small": "yes",  # the paper's own numbers satisfy its claims
        "proposed_std_below_prototype": "yes",
    }
    gap = (8 * 0.01 + abs(0.0 - PAPER_RESULTS["table5"]["prototype"]["medium"]["mean"])) / 9
    assert y["gap_means"] == pytest.approx(gap)
    assert y["gap_stds"] == pytest.approx(0.02)
    assert y["medium_above_small"] == "no"


def test_table9_gap_and_c3_known_answer() -> None:
    paper = PAPER_RESULTS["table9"]
    ours = {
        m: {"total_actions_mean": v["total_actions_mean"] + 100, "total_actions_std": 1.0}
        for m, v in paper.items()
    }
    ours["proposed"]["total_actions_std"] = 2.0  # the proposed std above the prototype's
    sweep = {"experiment": "table9", "grid": {"A1": ["x"]}, "points": [_point("x", "table9", ours)]}
    rows = sweep_paper_rows(sweep)
    assert [r["method"] for r in rows] == list(ours)
    assert all(r["gap"] == pytest.approx(100.0) for r in rows)
    assert {r["C3"] for r in rows} == {"no"}
    assert rows[0]["paper_mean"] == paper["previous"]["total_actions_mean"]
    del ours["prototype"]
    assert {r["C3"] for r in sweep_paper_rows(sweep)} == {"n/a"}


def test_sweep_md_has_the_paper_and_claim_sections(tmp_path: Path) -> None:
    sweep = SweepConfig(experiment="table9", base=tiny9(), grid={"A12": ("add", "weight-0.5")})
    res = run_experiment(sweep, tmp_path, progress=False)
    text = res.files["sweep_md"].read_text()
    for heading in ("## Runs", "## Against the paper", "## Claim tests (pre-registered)"):
        assert heading in text
    assert "| gap | C3 |" in text and "C1" in text
