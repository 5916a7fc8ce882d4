"""Run-folder integrity: checked unit files, unreadable config.json, OSError, provenance,
code-change refusal and Ctrl-C with --jobs 2, on the local and the Ray backend (issue 11)."""

from __future__ import annotations

import errno
import io
import json
import logging
import os
import platform
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from _support.paper_configs import tiny9
from _support.procs import alive, children
from sgeval.cli import main
from sgeval.errors import ConfigError
from sgeval.paper import load_experiment, run_experiment
from sgeval.runs.provenance import cpu_model

CFG = tiny9(seeds=1)  # 3 units (one per method), well under a second each


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("reference")
    run_experiment(CFG, out, progress=False)
    return out


def _fresh_copy(reference: Path, tmp_path: Path) -> Path:
    out = tmp_path / "run"
    shutil.copytree(reference, out)
    return out


def _unit_paths(out: Path) -> list[Path]:
    return sorted((out / "units").glob("*.npz"))


def _summary(out: Path) -> dict:
    return json.loads((out / "summary.json").read_text())


def _resume_and_check(
    out: Path, reference: Path, damaged: Path, caplog: pytest.LogCaptureFixture
) -> None:
    with caplog.at_level(logging.WARNING, logger="sgeval"):
        res = run_experiment(CFG, out, progress=False)
    assert res.n_run == 1 and res.n_skipped == 2
    warnings = [r.getMessage() for r in caplog.records if "rejected" in r.getMessage()]
    assert len(warnings) == 1 and damaged.name in warnings[0] and "\n" not in warnings[0]
    assert (out / "rejected" / damaged.name).exists()
    assert damaged.exists()  # rerun and written again
    assert _summary(out) == _summary(reference)
    assert (out / "trials.csv").read_bytes() == (reference / "trials.csv").read_bytes()


def test_truncated_unit_is_moved_aside_and_rerun(
    reference: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    out = _fresh_copy(reference, tmp_path)
    victim = _unit_paths(out)[0]
    data = victim.read_bytes()
    victim.write_bytes(data[: len(data) // 2])
    _resume_and_check(out, reference, victim, caplog)


def test_empty_unit_is_moved_aside_and_rerun(
    reference: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    out = _fresh_copy(reference, tmp_path)
    victim = _unit_paths(out)[1]
    victim.write_bytes(b"")
    _resume_and_check(out, reference, victim, caplog)


def test_foreign_unit_is_moved_aside_and_rerun(
    reference: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    out = _fresh_copy(reference, tmp_path)
    first, second = _unit_paths(out)[:2]
    shutil.copyfile(first, second)  # another unit's content under this unit's name
    _resume_and_check(out, reference, second, caplog)


def test_unit_copied_in_from_another_config_is_rejected(
    reference: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    other = tmp_path / "other"
    run_experiment(tiny9(seeds=1, trials=12), other, progress=False)  # same unit ids
    out = _fresh_copy(reference, tmp_path)
    victim = _unit_paths(out)[2]
    shutil.copyfile(other / "units" / victim.name, victim)
    _resume_and_check(out, reference, victim, caplog)


def test_tampered_arrays_are_rejected(
    reference: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    out = _fresh_copy(reference, tmp_path)
    victim = _unit_paths(out)[0]
    with np.load(victim, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["trials.actions"] = arrays["trials.actions"] + 1  # header (and checksum) kept
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    victim.write_bytes(buf.getvalue())
    with pytest.raises(ConfigError, match="checksum"):
        load_experiment(out)  # reading back refuses it too
    _resume_and_check(out, reference, victim, caplog)


def test_summary_records_the_units_it_was_built_from(reference: Path) -> None:
    built = _summary(reference)["built_from"]
    headers = {}
    for path in _unit_paths(reference):
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["__meta__"]))
        headers[meta["unit_id"]] = meta
        assert meta["config_sha256"] and meta["seeds"]["seed"] == meta["seed"]
    assert [b["unit_id"] for b in built] == [u.unit_id for u in load_experiment(reference).units]
    for b in built:
        assert headers[b["unit_id"]]["arrays_sha256"] == b["arrays_sha256"]


@pytest.mark.parametrize("content", ["[]", "null", "garbage{", '{"experiment": 1}', ""])
def test_unreadable_config_json_is_refused_in_one_line(
    tmp_path: Path, content: str, capsys: pytest.CaptureFixture
) -> None:
    (tmp_path / "config.json").write_text(content)
    with pytest.raises(ConfigError, match=r"config\.json"):
        run_experiment(CFG, tmp_path, progress=False)
    with pytest.raises(ConfigError, match=r"config\.json"):
        load_experiment(tmp_path)
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "config.json" in err and "Traceback" not in err


def _fsync_failing_for(name: str, real: object):  # type: ignore[no-untyped-def]
    def fsync(fd: int) -> None:
        if name in os.readlink(f"/proc/self/fd/{fd}"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(fd)  # type: ignore[operator]

    return fsync


@pytest.mark.skipif(not Path("/proc/self/fd").exists(), reason="needs /proc")
def test_disk_full_one_line_no_temporaries_and_resume(
    reference: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture,
) -> None:
    out = tmp_path / "full"
    monkeypatch.setattr(os, "fsync", _fsync_failing_for("trials.csv", os.fsync))
    with pytest.raises(OSError, match="No space left") as info:
        run_experiment(CFG, out, progress=False)
    assert info.value.filename == str(out / "trials.csv")
    assert not list(out.rglob(".tmp-*"))
    # the CLI says it in one line, naming the path and the cause
    args = ["reproduce", "table9", "--out", str(tmp_path / "cli"), "--no-progress", "--jobs", "1"]
    args += ["--predictor", "last", "--seeds", "1", "--trials", "4", "--switch-after", "2"]
    assert main([*args, "--max-steps", "10"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "trials.csv" in err and "No space left on device" in err
    monkeypatch.undo()
    # space is back: the finished units are kept and the outputs written
    res = run_experiment(CFG, out, progress=False)
    assert res.n_skipped == 3 and res.n_run == 0
    assert (out / "trials.csv").read_bytes() == (reference / "trials.csv").read_bytes()


def test_startup_sweeps_temporaries_of_a_killed_run(reference: Path, tmp_path: Path) -> None:
    out = _fresh_copy(reference, tmp_path)
    stale = [out / ".tmp-trials.csv-4242", out / "units" / ".tmp-x.npz-4242"]
    for path in stale:
        path.write_bytes(b"partial")
    run_experiment(CFG, out, progress=False)
    assert not any(p.exists() for p in stale)


def test_out_naming_a_file_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    target = tmp_path / "a_file"
    target.write_text("x")
    with pytest.raises(ConfigError, match="is a file"):
        run_experiment(CFG, target, progress=False)
    assert main(["reproduce", "table9", "--out", str(target), "--predictor", "last"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is a file" in err


# -- provenance -----------------------------------------------------------------------------
def test_config_json_records_provenance(reference: Path) -> None:
    cfg = json.loads((reference / "config.json").read_text())
    assert set(cfg["code"]) == {"commit", "dirty", "diff_sha256"}
    if cfg["code"]["dirty"]:
        assert len(cfg["code"]["diff_sha256"]) == 64
    for key in ("argv", "started_at", "ended_at", "wall_time_s", "cpu_count"):
        assert cfg[key] is not None, key
    for name in ("numpy", "scipy", "scikit-learn", "numba", "gymnasium", "torch"):
        assert name in cfg["versions"], name
    assert cfg["versions"]["numpy"] == np.__version__
    assert cfg["versions"]["blas_ddot"] in ("fused", "plain", "other")
    session = cfg["sessions"][-1]
    assert session["ended_at"] >= session["started_at"] and session["wall_time_s"] >= 0
    assert session["cpu"] == cpu_model() and session["platform"] == platform.platform()


def test_cpu_model_reads_the_first_model_name(tmp_path: Path) -> None:
    info = tmp_path / "cpuinfo"
    info.write_text(
        "processor\t: 0\nvendor_id\t: X\nmodel name\t: Chip X 3000\n\n"
        "processor\t: 1\nmodel name\t: Chip Y\n"
    )
    assert cpu_model(info) == "Chip X 3000"


def test_cpu_model_without_a_model_name_falls_back(tmp_path: Path) -> None:
    fallback = platform.processor() or None
    blank = tmp_path / "blank"
    blank.write_text("processor\t: 0\nmodel name\t:   \n")
    assert cpu_model(blank) == fallback
    assert cpu_model(tmp_path / "missing") == fallback


def _set_last_code(out: Path, **code: object) -> None:
    path = out / "config.json"
    cfg = json.loads(path.read_text())
    cfg["sessions"][-1]["code"] = {**cfg["sessions"][-1]["code"], **code}
    path.write_text(json.dumps(cfg))


def test_resume_with_other_code_is_refused_unless_allowed(reference: Path, tmp_path: Path) -> None:
    out = _fresh_copy(reference, tmp_path)
    _set_last_code(out, commit="0" * 40, dirty=False, diff_sha256=None)
    with pytest.raises(ConfigError, match="--allow-code-change"):
        run_experiment(CFG, out, progress=False)
    res = run_experiment(CFG, out, progress=False, allow_code_change=True)
    assert res.n_skipped == 3
    sessions = json.loads((out / "config.json").read_text())["sessions"]
    assert sessions[-1]["allow_code_change"] is True
    # the new session's code is now the reference: resuming again needs no flag
    run_experiment(CFG, out, progress=False)


def test_report_provenance_lists_every_session(reference: Path, tmp_path: Path) -> None:
    from sgeval.runs.report import provenance_lines

    out = _fresh_copy(reference, tmp_path)
    _set_last_code(out, commit="0" * 40, dirty=True, diff_sha256="f" * 64)
    run_experiment(CFG, out, progress=False, allow_code_change=True)
    path = out / "config.json"
    cfg = json.loads(path.read_text())
    cfg["sessions"].insert(
        0, {"started_at": "2026-01-01T00:00:00Z", "code": {"commit": "a" * 40}, "cpu": "Chip X"}
    )
    path.write_text(json.dumps(cfg))  # a first session that was killed: no end recorded
    lines = provenance_lines(out)
    bullets = [line for line in lines if line.startswith("- ")]
    assert len(bullets) == len(cfg["sessions"]) == 3
    assert (
        bullets[0]
        == "- 2026-01-01T00:00:00Z, commit aaaaaaa on Chip X: did not finish (stopped or killed)"
    )
    assert f"commit 0000000+dirty on {cpu_model()}: " in bullets[1]
    assert bullets[2].endswith(
        "0 unit(s) run in " + f"{cfg['sessions'][2]['wall_time_s']:,.1f} s; "
        "resumed under changed code (--allow-code-change)"
    )


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (
            ["/venv/bin/sgeval", "reproduce", "table9", "--jobs", "2"],
            "sgeval reproduce table9 --jobs 2",
        ),
        (["/src/sgeval/cli/__main__.py", "sweep", "--out", "a b"], "sgeval sweep --out 'a b'"),
        (
            ["benchmarks/bench_table9.py", "--engine", "fast"],
            "python benchmarks/bench_table9.py --engine fast",
        ),
        (["ipykernel_launcher", "-f", "k.json"], "ipykernel_launcher -f k.json"),
        ([], None),
    ],
)
def test_command_line_names_the_program_that_started_the_run(
    tmp_path: Path, argv: list[str], expected: str | None
) -> None:
    from sgeval.runs.report import command_line

    (tmp_path / "config.json").write_text(json.dumps({"sessions": [{"argv": argv}]}))
    assert command_line(tmp_path) == expected
    assert command_line(tmp_path / "missing") is None


@pytest.mark.parametrize(
    "text",
    [
        "{not json",
        "[1, 2]",
        '{"versions": [1], "sessions": [3, {"code": 5, "wall_time_s": "x"}], "argv": 7}',
        '{"sessions": ["argv"]}',
    ],
)
def test_report_helpers_describe_a_malformed_config_json_without_raising(
    tmp_path: Path, text: str
) -> None:
    from sgeval.runs.report import command_line, command_markdown, provenance_lines

    (tmp_path / "config.json").write_text(text)
    assert command_line(tmp_path) is None
    assert command_markdown(tmp_path) == "Command: not recorded in config.json."
    lines = provenance_lines(tmp_path)
    if text.startswith("{not") or text.startswith("["):
        assert lines == []
    else:  # what is recorded is reported; the entries of the wrong type are left out
        assert lines[:3] == ["Versions: .", "", "Git commit: None."]
        bullets = [line for line in lines if line.startswith("- ")]
        assert bullets == (
            ["- ?, commit unknown: did not finish (stopped or killed)"] if "code" in text else []
        )


def test_command_markdown_quotes_the_recorded_command(tmp_path: Path) -> None:
    from sgeval.runs.report import command_markdown

    argv = ["/venv/bin/sgeval", "reproduce", "table9", "--out", "a b"]
    (tmp_path / "config.json").write_text(json.dumps({"argv": argv}))
    assert command_markdown(tmp_path) == "Command: `sgeval reproduce table9 --out 'a b'`"


def test_cli_code_change_refusal_names_the_flag(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    args = ["reproduce", "table9", "--out", str(tmp_path), "--no-progress", "--jobs", "1"]
    args += ["--predictor", "last", "--seeds", "1", "--trials", "4", "--switch-after", "2"]
    args += ["--max-steps", "10"]
    assert main(args) == 0
    capsys.readouterr()
    _set_last_code(tmp_path, commit="0" * 40)
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--allow-code-change" in err
    assert main([*args, "--allow-code-change"]) == 0
    assert "3 already finished, 0 run" in capsys.readouterr().out


def test_dirty_hash_change_is_refused(reference: Path, tmp_path: Path) -> None:
    out = _fresh_copy(reference, tmp_path)
    path = out / "config.json"
    cfg = json.loads(path.read_text())
    code = dict(cfg["sessions"][-1]["code"])
    code.update(dirty=True, diff_sha256="f" * 64)
    cfg["sessions"][-1]["code"] = code
    path.write_text(json.dumps(cfg))
    with pytest.raises(ConfigError, match="allow-code-change"):
        run_experiment(CFG, out, progress=False)


# -- Ctrl-C ---------------------------------------------------------------------------------


def _psutil_children(pid: int) -> list[int]:
    try:
        import psutil
    except ImportError:
        return children(pid)
    try:
        return [c.pid for c in psutil.Process(pid).children(recursive=True)]
    except psutil.NoSuchProcess:
        return []


def _interrupt(proc: subprocess.Popen[str], presses: int, *, group: bool = False) -> str:
    """Press Ctrl-C ``presses`` times, to the command or (``group``) to its whole process
    group as a terminal does, and check the exit: status 130 within 2 s of the first
    press, the resume hint, no traceback. Returns what it wrote to stderr."""
    t0 = time.monotonic()
    for _ in range(presses):
        if group:
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGINT)
        time.sleep(0.1)
    rc = proc.wait(timeout=30)
    elapsed = time.monotonic() - t0
    err = proc.stderr.read() if proc.stderr else ""
    assert rc == 130, err
    assert elapsed < 2.0, elapsed
    assert "run the same command again to resume" in err
    assert "Traceback" not in err, err
    return err


@pytest.mark.skipif(not Path("/proc").exists(), reason="needs /proc")
@pytest.mark.parametrize("presses", [1, 2])
def test_ctrl_c_with_two_jobs_stops_at_once(tmp_path: Path, presses: int) -> None:
    out = tmp_path / "run"
    # 6 units of several seconds each with the cheap predictor: long enough to interrupt
    cmd = [sys.executable, "-m", "sgeval.cli", "reproduce", "table9", "--out", str(out)]
    cmd += ["--predictor", "last", "--seeds", "2", "--trials", "300", "--switch-after", "150"]
    cmd += ["--jobs", "2", "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        workers: list[int] = []
        while len(workers) < 2:  # the two pool workers (and the resource tracker) exist
            assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
            assert time.monotonic() < deadline, "the workers did not start"
            time.sleep(0.2)
            workers = _psutil_children(proc.pid)
        time.sleep(3.0)  # let them start their units
        workers = _psutil_children(proc.pid)
        _interrupt(proc, presses)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    deadline = time.monotonic() + 2
    while any(alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [w for w in workers if alive(w)], "a worker survived Ctrl-C"


def _session(sid: int) -> dict[int, str]:
    """Live processes of session ``sid`` (pid -> command line). Ray's workers set their
    own process group but stay in the session of the run that started them."""
    found = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmdline = (stat.parent / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except (OSError, UnicodeDecodeError):
            continue
        if int(fields[3]) == sid and fields[0] != "Z":  # fields[3]: session id
            found[int(stat.parent.name)] = cmdline.strip()
    return found


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc").exists(), reason="needs /proc")
@pytest.mark.parametrize("presses", [1, 2])
def test_ctrl_c_with_ray_stops_at_once(tmp_path: Path, presses: int) -> None:
    """The same with ``--backend ray``: the running tasks' workers are killed, the local
    Ray instance is shut down, and no process the run started (raylet, GCS, helpers,
    workers) survives."""
    pytest.importorskip("ray")
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "sgeval.cli", "reproduce", "table9", "--out", str(out)]
    cmd += ["--predictor", "last", "--seeds", "2", "--trials", "300", "--switch-after", "150"]
    cmd += ["--jobs", "2", "--no-progress", "--backend", "ray"]
    # its own session: a press of Ctrl-C in a terminal goes to the whole process group,
    # and the session holds every process the run starts
    proc = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        deadline = time.monotonic() + 180  # Ray's start-up takes 6-15 s on two shared cores
        while not any("ray::run_unit" in c for c in _session(proc.pid).values()):
            if proc.poll() is not None:
                err = proc.stderr.read() if proc.stderr else ""
                if "Traceback" in err and "ray/_private" in err:  # Ray itself cannot start
                    pytest.skip(f"Ray cannot start here: {err.strip().splitlines()[-1]}")
                pytest.fail(f"the run ended before its units started: {err}")
            assert time.monotonic() < deadline, "the Ray workers did not start their units"
            time.sleep(0.2)
        time.sleep(1.0)  # both units under way
        started = _session(proc.pid)
        _interrupt(proc, presses, group=presses > 1)  # 2 presses: as from a terminal
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert any("raylet" in c for c in started.values()), started  # the scan sees Ray
    deadline = time.monotonic() + 2.0
    while _session(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _session(proc.pid), f"processes of the run survived Ctrl-C: {_session(proc.pid)}"
