"""Report figures and report.md are written atomically (issue 11): a full disk while
``sgeval report`` writes leaves neither a truncated file nor a temporary one, the
error is one line, and the files of the previous report stay intact.

A full disk is simulated twice over, so the test fails for a direct write as well as
for a bad atomic one: ``Figure.savefig`` given a path writes half the image and raises
``ENOSPC`` (what matplotlib writing straight into the target does on a full disk), and
``os.fsync`` raises ``ENOSPC`` for the file being written (what the atomic writer meets).
Mounting a small tmpfs needs root, which the tests do not assume.
"""

from __future__ import annotations

import errno
import io
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.figure import Figure

from _support.paper_configs import tiny9
from sgeval.cli import main
from sgeval.paper import load_experiment, run_experiment
from sgeval.paper.diagnostics import plot_q_traces
from sgeval.paper.report import write_report
from sgeval.runs.store import save_figure

pytestmark = pytest.mark.skipif(not Path("/proc/self/fd").exists(), reason="needs /proc")


def _disk_full_for(monkeypatch: pytest.MonkeyPatch, name: str) -> None:
    """Make every write of a file whose name contains ``name`` fail with ENOSPC."""
    real_fsync, real_savefig = os.fsync, Figure.savefig

    def fsync(fd: int) -> None:
        if name in os.readlink(f"/proc/self/fd/{fd}"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real_fsync(fd)

    def savefig(self: Figure, fname: Any, **kwargs: Any) -> None:
        if isinstance(fname, str | os.PathLike) and name in os.fspath(fname):
            buf = io.BytesIO()
            real_savefig(self, buf, **kwargs)
            Path(fname).write_bytes(buf.getvalue()[: len(buf.getvalue()) // 2])
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), os.fspath(fname))
        real_savefig(self, fname, **kwargs)

    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(Figure, "savefig", savefig)


@pytest.fixture(scope="module")
def run9(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("run9")
    run_experiment(tiny9(seeds=1), out, progress=False)
    return out


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


@pytest.mark.parametrize("name", ["fig12_actions_per_trial.png", "routes.png", "report.md"])
def test_full_disk_during_report_leaves_no_partial_file(
    run9: Path,
    tmp_path: Path,
    name: str,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture,
) -> None:
    out = tmp_path / "run"
    shutil.copytree(run9, out)
    # first time: nothing there yet, so nothing must appear
    with monkeypatch.context() as m:
        _disk_full_for(m, name)
        assert main(["report", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and name in err and "No space left on device" in err
    assert "Traceback" not in err
    assert not (out / name).exists()
    assert not list(out.rglob(".tmp-*"))
    # a complete report, then a failing rewrite: the old file stays as it was
    write_report(load_experiment(out))
    before = _snapshot(out)
    with monkeypatch.context() as m:
        _disk_full_for(m, name)
        with pytest.raises(OSError, match="No space left") as info:
            write_report(load_experiment(out))
    assert info.value.filename == str(out / name)
    assert _snapshot(out)[name] == before[name]
    assert not list(out.rglob(".tmp-*"))


def test_save_figure_writes_the_same_image_as_savefig(tmp_path: Path) -> None:
    fig = Figure(figsize=(2, 2))
    fig.subplots().plot([0, 1], [1, 0])
    save_figure(fig, tmp_path / "a.png", dpi=50)
    fig.savefig(tmp_path / "b.png", dpi=50)
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
    assert (tmp_path / "a.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "b.png"]


def test_diagnostics_figure_is_atomic(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    trace = {
        "method": np.array(["proposed", "proposed"]),
        "move": np.array(["opened (1, 1) right", "opened (1, 1) right"]),
        "trial": np.array([1, 2]),
        "q": np.array([0.0, 0.5]),
    }
    path = tmp_path / "q_traces.png"
    _disk_full_for(monkeypatch, path.name)
    with pytest.raises(OSError, match="No space left") as info:
        plot_q_traces(trace, methods=("proposed",), path=path, switch_after=1)
    assert info.value.filename == str(path)
    assert list(tmp_path.iterdir()) == []
    monkeypatch.undo()
    plot_q_traces(trace, methods=("proposed",), path=path, switch_after=1)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
