"""Runs examples/sb3_sge.py for a few hundred steps."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path
from types import ModuleType

import pytest

pytest.importorskip("stable_baselines3")

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "sb3_sge.py"


def load_example() -> ModuleType:
    spec = importlib.util.spec_from_file_location("sb3_sge_example", EXAMPLE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_sb3_example_runs_and_logs_curiosity_and_fear(capsys: pytest.CaptureFixture[str]) -> None:
    summary = load_example().main(
        ["--steps", "256", "--seed", "0", "--n-steps", "128", "--n-epochs", "2"]
    )
    out = capsys.readouterr().out
    assert "mean_curiosity" in out and "mean_fear" in out
    assert summary["steps"] == 256
    for key in ("mean_curiosity", "mean_fear", "mean_E"):
        assert 0.0 <= summary[key] <= 1.0
    assert -1.0 <= summary["mean_intrinsic"] <= 1.0
    assert math.isfinite(summary["mean_extrinsic"])


def test_sb3_example_is_reproducible() -> None:
    example = load_example()
    args = ["--steps", "64", "--seed", "3", "--n-steps", "64", "--n-epochs", "1"]
    assert example.main(args) == example.main(args)
