"""Benchmark run folders get the reproduction runner's integrity and provenance checks
(issue 11): checked unit files, ``built_from`` in ``summary.json``, sessions in
``config.json``, and resuming with other code refused unless ``--allow-code-change``."""

from __future__ import annotations

import json
import logging
import shutil
from pathlib import Path

import numpy as np
import pytest

from sgeval.benchmark import VibrationGridBenchConfig, load_benchmark, run_benchmark
from sgeval.cli import main
from sgeval.errors import ConfigError

CFG = VibrationGridBenchConfig(
    methods=("none", "count"), seeds=2, trials=3, switch_after=2, max_steps=12
)
CLI = ["bench", "vibration-grid", "--methods", "none", "count", "--seeds", "2"]
CLI += ["--trials", "3", "--switch-after", "2", "--max-steps", "12", "--no-progress"]


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("bench_reference")
    run_benchmark(CFG, out, progress=False, report=False)
    return out


def _copy(reference: Path, tmp_path: Path) -> Path:
    out = tmp_path / "run"
    shutil.copytree(reference, out)
    return out


def _set_last_code(out: Path, **code: object) -> None:
    path = out / "config.json"
    cfg = json.loads(path.read_text())
    cfg["sessions"][-1]["code"] = {**cfg["sessions"][-1]["code"], **code}
    path.write_text(json.dumps(cfg))


def test_summary_records_the_units_it_was_built_from(reference: Path) -> None:
    summary = json.loads((reference / "summary.json").read_text())
    built = summary["built_from"]
    assert [b["unit_id"] for b in built] == [u.unit_id for u in load_benchmark(reference).units]
    for b in built:
        with np.load(reference / "units" / f"{b['unit_id']}.npz", allow_pickle=False) as data:
            header = json.loads(str(data["__meta__"]))
        assert header["arrays_sha256"] == b["arrays_sha256"] and header["config_sha256"]
    assert load_benchmark(reference).summary == summary


def test_config_json_records_sessions(reference: Path) -> None:
    cfg = json.loads((reference / "config.json").read_text())
    assert set(cfg["code"]) == {"commit", "dirty", "diff_sha256"}
    assert cfg["git_commit"] == cfg["code"]["commit"]
    session = cfg["sessions"][-1]
    assert session["allow_code_change"] is False
    assert session["ended_at"] >= session["started_at"] and session["n_run"] == 4
    assert cfg["versions"]["numpy"] == np.__version__


def test_resume_with_other_code_is_refused_unless_allowed(reference: Path, tmp_path: Path) -> None:
    out = _copy(reference, tmp_path)
    _set_last_code(out, commit="0" * 40, dirty=False, diff_sha256=None)
    with pytest.raises(ConfigError, match="--allow-code-change"):
        run_benchmark(CFG, out, progress=False, report=False)
    assert len(json.loads((out / "config.json").read_text())["sessions"]) == 1  # unchanged
    res = run_benchmark(CFG, out, progress=False, report=False, allow_code_change=True)
    assert (res.n_run, res.n_skipped) == (0, 4)
    sessions = json.loads((out / "config.json").read_text())["sessions"]
    assert sessions[-1]["allow_code_change"] is True
    run_benchmark(CFG, out, progress=False, report=False)  # the new code is the reference now


def test_dirty_hash_change_is_refused(reference: Path, tmp_path: Path) -> None:
    out = _copy(reference, tmp_path)
    _set_last_code(out, dirty=True, diff_sha256="f" * 64)
    with pytest.raises(ConfigError, match="allow-code-change"):
        run_benchmark(CFG, out, progress=False, report=False)


def test_cli_allow_code_change(
    reference: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = _copy(reference, tmp_path)
    _set_last_code(out, commit="0" * 40)
    assert main([*CLI, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--allow-code-change" in err
    assert main([*CLI, "--out", str(out), "--allow-code-change"]) == 0
    assert "4 units (4 already finished, 0 run)" in capsys.readouterr().out


def test_truncated_unit_is_moved_aside_and_rerun(
    reference: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    out = _copy(reference, tmp_path)
    damaged = out / "units" / "vibration_grid_count_seed1.npz"
    damaged.write_bytes(damaged.read_bytes()[:100])
    with pytest.raises(ConfigError, match="cannot be used"):
        load_benchmark(out)
    with caplog.at_level(logging.WARNING, logger="sgeval"):
        res = run_benchmark(CFG, out, progress=False, report=False)
    assert (res.n_run, res.n_skipped) == (1, 3)
    assert any(damaged.name in r.getMessage() for r in caplog.records)
    assert (out / "rejected" / damaged.name).exists()
    for name in ("summary.json", "trials.csv"):
        assert (out / name).read_bytes() == (reference / name).read_bytes()


def test_unit_of_another_config_is_rejected(reference: Path, tmp_path: Path) -> None:
    other = tmp_path / "other"
    cfg = VibrationGridBenchConfig(
        methods=("none",), seeds=2, trials=4, switch_after=2, max_steps=12
    )
    run_benchmark(cfg, other, progress=False, report=False)
    out = _copy(reference, tmp_path)
    name = "vibration_grid_none_seed0.npz"
    shutil.copy(other / "units" / name, out / "units" / name)
    res = run_benchmark(CFG, out, progress=False, report=False)
    assert (res.n_run, res.n_skipped) == (1, 3)
    assert (out / "summary.json").read_bytes() == (reference / "summary.json").read_bytes()


def test_folder_problems_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    target = tmp_path / "a_file"
    target.write_text("x")
    assert main([*CLI, "--out", str(target)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is a file" in err
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "config.json").write_text("[]")
    assert main([*CLI, "--out", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "config.json" in err
    with pytest.raises(ConfigError, match=r"config\.json"):
        load_benchmark(bad)
