"""benchmarks/bench_table9.py (the documented command of docs/performance.md, "Table 9")."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_table9.py"
SMALL = ["--engine", "fast", "--seeds", "2", "--trials", "2", "--switch-after", "1", "--jobs", "1"]


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=600
    )


def test_prints_the_row_and_the_totals_of_its_run_folder(tmp_path: Path) -> None:
    out = tmp_path / "t9"
    proc = run(*SMALL, "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    row = next(line for line in lines if line.startswith("| fast | 1 | 2 x 2 |"))
    summary = json.loads((out / "summary.json").read_text())["table9"]
    actions = sum(sum(r["total_actions_per_seed"]) for r in summary.values())
    assert f"| {actions * 100:,} |" in row  # 100 inputs per action
    for method, r in summary.items():
        assert f"{method}: total actions {r['total_actions_mean']:,.1f} +- " in proc.stdout
    assert "no target applies" in proc.stdout


def test_refuses_a_folder_that_holds_a_run(tmp_path: Path) -> None:
    out = tmp_path / "t9"
    out.mkdir()
    (out / "config.json").write_text("{}")
    proc = run(*SMALL, "--out", str(out))
    assert proc.returncode == 2
    assert "not empty" in proc.stdout
    assert sorted(p.name for p in out.iterdir()) == ["config.json"]
