"""The ``sgeval`` command line, driven through ``main([...])`` on tiny settings."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from sgeval.cli import build_parser, main

TINY9 = [
    "--predictor", "last", "--trials", "6", "--switch-after", "3", "--seeds", "2",
    "--max-steps", "25", "--jobs", "1", "--no-progress",
]  # fmt: skip
TINY5 = ["--predictor", "last", "--jobs", "1", "--no-progress"]


def test_reproduce_table9_prints_side_by_side(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    rc = main(["reproduce", "table9", "--out", str(tmp_path), *TINY9])
    out = capsys.readouterr().out
    assert rc == 0
    assert "total actions (this run)" in out and "total actions (paper)" in out
    assert "79,794.8 ± 93.7" in out and "20,069.6 ± 462.5" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert list(summary["table9"]) == ["previous", "prototype", "proposed"]
    assert len(summary["table9"]["proposed"]["total_actions_per_seed"]) == 2
    for name in ("report.md", "fig12_actions_per_trial.png", "routes.png", "trials.csv"):
        assert (tmp_path / name).exists(), name
    # run again: everything is resumed, nothing rerun
    assert main(["reproduce", "table9", "--out", str(tmp_path), *TINY9]) == 0
    assert "6 already finished, 0 run" in capsys.readouterr().out


def test_reproduce_table5_prints_side_by_side(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    rc = main(["reproduce", "table5", "--out", str(tmp_path), "--methods", "proposed", *TINY5])
    out = capsys.readouterr().out
    assert rc == 0
    assert "small (this run)" in out and "0.8330 ± 0.0881" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert list(summary["table5"]) == ["proposed"]
    assert set(summary["table5"]["proposed"]) == {"small", "medium", "large"}
    assert (tmp_path / "inputs.csv.gz").exists() and (tmp_path / "fig10_evaluation.png").exists()


def test_options_reach_the_config(tmp_path: Path) -> None:
    args = ["--methods", "proposed", "--seed", "3", "--sge-weight", "0.5", "--engine", "fast"]
    assert main(["reproduce", "table9", "--out", str(tmp_path), *TINY9, *args]) == 0
    cfg = json.loads((tmp_path / "config.json").read_text())["config"]
    assert (cfg["methods"], cfg["seed0"], cfg["sge_weight"], cfg["engine"]) == (
        ["proposed"],
        3,
        0.5,
        "fast",
    )
    assert (cfg["trials"], cfg["switch_after"], cfg["seeds"], cfg["max_steps"]) == (6, 3, 2, 25)


def test_quick_flags_and_overrides(tmp_path: Path) -> None:
    parser = build_parser()
    args = parser.parse_args(["reproduce", "table9", "--out", "x", "--quick", "--trials", "7"])
    from sgeval.cli.main import experiment_config_from_args

    cfg = experiment_config_from_args("table9", args)
    assert (cfg.trials, cfg.seeds, cfg.switch_after) == (7, 2, 50)  # quick, with an override


def test_reproduce_quick_runs_both(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    rc = main(["reproduce", "quick", "--out", str(tmp_path), "--methods", "proposed", *TINY9])
    out = capsys.readouterr().out
    assert rc == 0
    assert (tmp_path / "table5" / "report.md").exists()
    assert (tmp_path / "table9" / "report.md").exists()
    assert "small (this run)" in out and "total actions (this run)" in out
    assert str(tmp_path / "table9" / "report.md") in out


def test_sweep_command(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    rc = main(
        [
            "sweep", "--out", str(tmp_path), "--experiment", "table9",
            "--grid", "A7=ar-1,time", "--grid", "A12=add,task-only",
            "--methods", "proposed", *TINY9,
        ]
    )  # fmt: skip
    out = capsys.readouterr().out
    assert rc == 0
    assert "A7=time,A12=task-only" in out
    assert len((tmp_path / "sweep.csv").read_text().splitlines()) == 1 + 4
    assert (tmp_path / "sweep.md").exists()


def test_readings_and_report_commands(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["readings"]) == 0
    out = capsys.readouterr().out
    assert "A7" in out and "presets (--reading): literal" in out
    main(["reproduce", "table5", "--out", str(tmp_path), "--methods", "previous", *TINY5])
    capsys.readouterr()
    (tmp_path / "report.md").unlink()
    assert main(["report", str(tmp_path)]) == 0
    assert (tmp_path / "report.md").exists()


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["reproduce", "table9", "--out", "x", "--trials", "0"], "--trials"),
        (["reproduce", "table9", "--out", "x", "--jobs", "two"], "--jobs"),
        (["reproduce", "table9", "--out", "x", "--engine", "gpu"], "--engine"),
        (["reproduce", "table9", "--out", "x", "--methods", "nope"], "--methods"),
        (["reproduce", "table9", "--out", "x", "--reading", "nope"], "--reading"),
        (["reproduce", "table9", "--out", "x", "--backend", "dask"], "--backend"),
        (["reproduce", "table5", "--out", "x", "--seed", "-1"], "--seed"),
        (["reproduce", "table9"], "--out"),
        (["sweep", "--out", "x", "--experiment", "table9", "--grid", "A7"], "--grid"),
        (["sweep", "--out", "x", "--grid", "A7=ar-1"], "--experiment"),
    ],
)
def test_bad_values_exit_naming_the_option(
    argv: list[str], option: str, capsys: pytest.CaptureFixture
) -> None:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert option in capsys.readouterr().err


def test_config_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["reproduce", "table9", "--out", str(tmp_path), *TINY9]) == 0
    capsys.readouterr()
    # the same folder with another config is refused, without a traceback
    rc = main(["reproduce", "table9", "--out", str(tmp_path), *TINY9, "--trials", "7"])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("sgeval: error:") and "trials" in err and "Traceback" not in err
    # an unknown register reading in a sweep grid
    rc = main(
        ["sweep", "--out", str(tmp_path / "s"), "--experiment", "table9", "--grid", "A7=nope"]
    )
    err = capsys.readouterr().err
    assert rc == 2 and "A7" in err and "Traceback" not in err
    # --address without --backend ray
    rc = main(["reproduce", "table5", "--out", str(tmp_path / "t5"), *TINY5, "--address", "auto"])
    assert rc == 2 and "address" in capsys.readouterr().err


def test_console_script_entry_point() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "sgeval.cli", "readings"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0 and "A15" in proc.stdout


# -- issue 11: one-line failures, the Table 9 switch check ------------------------------------
SWITCH = [
    "--predictor",
    "last",
    "--seeds",
    "1",
    "--max-steps",
    "10",
    "--jobs",
    "1",
    "--no-progress",
]


def test_switch_after_at_or_beyond_trials_is_an_error(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    for switch in ("4", "9"):
        args = ["reproduce", "table9", "--out", str(tmp_path / switch), "--trials", "4"]
        assert main([*args, "--switch-after", switch, *SWITCH]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "--no-switch" in err and "switch_after" in err
        assert not (tmp_path / switch).exists()  # refused before anything is written


@pytest.mark.parametrize("flag", [["--switch-after", "0"], ["--no-switch"]])
def test_never_switching_is_explicit(tmp_path: Path, flag: list[str]) -> None:
    args = ["reproduce", "table9", "--out", str(tmp_path), "--trials", "3", *flag, *SWITCH]
    assert main(args) == 0
    cfg = json.loads((tmp_path / "config.json").read_text())["config"]
    assert cfg["switch_after"] >= cfg["trials"] == 3
    with (tmp_path / "trials.csv").open() as fh:
        layouts = {row.split(",")[4] for row in list(fh)[1:]}
    assert layouts == {"0"}  # every trial on layout a


def test_debug_shows_the_traceback(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    (tmp_path / "config.json").write_text("null")
    assert main(["report", str(tmp_path)]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    from sgeval.errors import ConfigError

    with pytest.raises(ConfigError, match=r"config\.json"):
        main(["--debug", "report", str(tmp_path)])


def test_oserror_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture, monkeypatch: pytest.MonkeyPatch
) -> None:
    import os

    def refuse(*_args: object, **_kw: object) -> None:
        raise PermissionError(13, "Permission denied", str(tmp_path / "units"))

    monkeypatch.setattr(os, "replace", refuse)
    args = ["reproduce", "table9", "--out", str(tmp_path), "--trials", "4", "--switch-after", "2"]
    assert main([*args, *SWITCH]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Permission denied" in err and str(tmp_path) in err
