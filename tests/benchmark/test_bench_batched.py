"""benchmarks/bench_batched.py: the batched ratio, the predictors-alone ratio measured in
the same steps, and the target line that docs/performance.md quotes."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_batched.py"


def test_prints_both_ratios_for_each_engine_and_the_verdict() -> None:
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--envs", "3", "--steps", "2", "--repeats", "2"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    for engine in ("exact", "fast"):
        repeats = re.findall(
            rf"^  {engine} +loop +[\d.]+ env-steps/s  batched +[\d.]+ env-steps/s  ratio +"
            r"([\d.]+)x .*predictors alone ([\d.]+)x\)$",
            out,
            flags=re.M,
        )
        assert len(repeats) == 2, out
        summary = re.search(
            rf"^  {engine} +ratio range ([\d.]+)-([\d.]+)x \(results equal: yes\); predictors "
            r"alone, same steps and threads: ([\d.]+)-([\d.]+)x$",
            out,
            flags=re.M,
        )
        assert summary is not None, out
        ratios = sorted(float(r) for r, _ in repeats)
        alone = sorted(float(a) for _, a in repeats)
        assert (float(summary[1]), float(summary[2])) == (ratios[0], ratios[-1])
        assert (float(summary[3]), float(summary[4])) == (alone[0], alone[-1])
        assert all(r > 0.0 for r in ratios + alone)
    assert re.search(r"^TARGET batched >= 1\.7x the loop for 3 envs .*: (MET|NOT MET)", out, re.M)
