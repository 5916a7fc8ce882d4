"""Per-trial progress from worker processes: progress files and the parent's bar."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from _support.paper_configs import tiny9
from sgeval.paper import run_experiment
from sgeval.runs.progress import PROGRESS_PREFIX, ProgressFile, read_progress, trial_bar
from sgeval.runs.store import sweep_temporaries


def test_progress_file_records_throttles_and_reads_back(tmp_path: Path) -> None:
    rep = ProgressFile(tmp_path, interval=3600.0)
    rep("u1", 1)
    rep("u1", 2)  # within the interval: not written
    assert read_progress(tmp_path, ["u1", "u2"]) == {"u1": 1, "u2": 0}
    rep("u1", 5, final=True)  # the last trial is always written
    assert read_progress(tmp_path, ["u1"]) == {"u1": 5}
    assert [p.name for p in tmp_path.iterdir()] == [f"{PROGRESS_PREFIX}u1"]
    sweep_temporaries(tmp_path)  # a killed run's progress files go with the resume
    assert not list(tmp_path.iterdir())


def test_trial_bar_counts_reported_and_finished_units(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with trial_bar(tmp_path, {"a": 10, "b": 10}, enabled=True, poll=0.01) as (rep, finished):
        rep("a", 4, final=True)
        time.sleep(0.2)
        assert "4/20" in capsys.readouterr().err
        finished("a")  # its trials count in full and its file goes
        rep("b", 3, final=True)
        time.sleep(0.2)
        assert "13/20" in capsys.readouterr().err
        assert not (tmp_path / f"{PROGRESS_PREFIX}a").exists()


def test_pool_run_shows_trial_progress_and_leaves_no_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = tiny9()
    one = run_experiment(cfg, tmp_path / "one", jobs=1, progress=False)
    two = run_experiment(cfg, tmp_path / "two", jobs=2, progress=True)
    err = capsys.readouterr().err
    assert "trials" in err and f"{len(two.units) * cfg.trials}/{len(two.units) * cfg.trials}" in err
    assert not list((tmp_path / "two" / "units").glob(".tmp-*"))
    for a, b in zip(one.results, two.results, strict=True):  # progress changes no result
        np.testing.assert_array_equal(a.tables["trials"]["actions"], b.tables["trials"]["actions"])
