"""benchmarks/profile_predictors.py: the per-configuration split and the mix timing that
docs/performance.md quotes."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "profile_predictors.py"


def run(*args: str) -> str:
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--actions", "1", *args],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_per_config_prints_one_row_per_configuration() -> None:
    rows = [line for line in run("--per-config").splitlines() if re.match(r"\| \d", line)]
    assert len(rows) == 12  # 3 amplitudes x 2 feature kinds x 2 gammas
    assert {tuple(r.split(" | ")[1:3]) for r in rows} == {
        (f, g) for f in ("ar", "time") for g in ("scale", "0.5")
    }
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        full, without = float(cells[3]), float(cells[4])
        mean_it, median_it = (float(x) for x in cells[6].split(" / "))
        assert full > 0.0 and without > 0.0
        assert mean_it >= 0.0 and median_it >= 0.0


def test_mix_repeats_prints_the_least_and_the_median() -> None:
    out = run("--mix-repeats", "3")
    m = re.search(r"\((\d+) inputs, 3 repeats\): least ([\d.]+) us per input, median ([\d.]+)", out)
    assert m is not None, out
    assert int(m.group(1)) == 12 * 100
    assert 0.0 < float(m.group(2)) <= float(m.group(3))
