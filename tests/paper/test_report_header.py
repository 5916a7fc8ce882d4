"""Every report.md opens with the readings, the command, a verdict and the departures."""

from __future__ import annotations

from pathlib import Path

from _support.paper_configs import tiny5, tiny9
from sgeval.paper import Table5Config, Table9Config, run_experiment
from sgeval.paper.report import departures, write_report


def test_the_paper_s_own_settings_depart_from_nothing() -> None:
    assert departures(Table9Config()) == []
    assert departures(Table5Config()) == []
    assert departures(Table9Config(seeds=2, methods=("proposed",), record_actions=True)) == []


def test_a_task_only_run_is_flagged_not_labelled_as_the_paper_s_method() -> None:
    flagged = departures(Table9Config(sge_weight=0.0, predictor="last"))
    assert "sge_weight = 0.0 (the paper: 1.0)" in flagged
    assert "predictor = last (the paper: svr)" in flagged


def _head(report: Path) -> str:
    text = report.read_text()
    return text.split("\n## ")[0].split("\n| method")[0]


def test_table9_report_opens_with_verdict_and_flags(tmp_path: Path) -> None:
    result = run_experiment(tiny9(), tmp_path / "r9", jobs=1, progress=False)
    head = _head(write_report(result)["report"])
    assert "**Verdict:** of the paper's Table 9 claims" in head
    assert "docs/reproduction.md" in head
    assert "too few to show the paper's convergence" in head
    assert "> **Departs from the paper:**" in head and "trials = 8 (the paper: 800)" in head


def test_table5_report_opens_with_verdict(tmp_path: Path) -> None:
    result = run_experiment(tiny5(), tmp_path / "r5", jobs=1, progress=False)
    head = _head(write_report(result)["report"])
    assert "**Verdict:** this run does not reproduce the paper's Table 5" in head
    assert "predictor = last (the paper: svr)" in head
