"""The fast SVR engine reproduces the exact engine's Table 5 (means and stds to 1e-4)."""

from __future__ import annotations

from pathlib import Path

from sgeval.paper import Table5Config, run_experiment


def test_fast_engine_table5_within_1e4_of_exact(tmp_path: Path) -> None:
    # the paper's corridor: 45 actions x 100 inputs per method, all three methods
    tables = {
        engine: run_experiment(
            Table5Config(engine=engine), tmp_path / engine, progress=False
        ).summary["table5"]
        for engine in ("exact", "fast")
    }
    gaps = []
    for method in ("previous", "prototype", "proposed"):
        for vibration in ("small", "medium", "large"):
            for stat in ("mean", "std"):
                ex = tables["exact"][method][vibration][stat]
                fa = tables["fast"][method][vibration][stat]
                gaps.append(abs(ex - fa))
    assert len(gaps) == 18
    assert max(gaps) <= 1e-4, gaps
    # a different solver, not a copy of the exact engine: some cell does move
    assert max(gaps) > 0.0
