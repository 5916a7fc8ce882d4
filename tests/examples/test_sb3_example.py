"""Runs examples/sb3_sge.py for a few hundred steps."""

from __future__ import annotations

import math
from types import ModuleType

import pytest

from _support.scripts import load_script

pytest.importorskip("stable_baselines3")


def load_example() -> ModuleType:
    return load_script("examples/sb3_sge.py")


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
