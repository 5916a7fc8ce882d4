"""Smoke test of examples/cleanrl_ppo_intrinsic.py: a tiny run with each intrinsic reward."""

from __future__ import annotations

import math
from types import ModuleType

import pytest

from _support.scripts import load_script

pytest.importorskip("torch")

TINY = ["--total-timesteps", "128", "--num-envs", "2", "--num-steps", "32", "--update-epochs", "1"]


def load_example() -> ModuleType:
    return load_script("examples/cleanrl_ppo_intrinsic.py")


@pytest.mark.parametrize("intrinsic", ["none", "count", "icm", "rnd", "sge"])
def test_cleanrl_example_runs(intrinsic: str, capsys: pytest.CaptureFixture[str]) -> None:
    summary = load_example().main(
        [*TINY, "--intrinsic", intrinsic, "--sge-predictor", "last", "--seed", "1"]
    )
    assert f"PPO + {intrinsic}" in capsys.readouterr().out
    assert summary["steps"] == 128
    if intrinsic == "none":
        assert summary["mean_intrinsic"] == 0.0
    else:
        assert math.isfinite(summary["mean_intrinsic"]) and summary["mean_intrinsic"] != 0.0
    if intrinsic in ("count", "sge"):
        assert -1.0 <= summary["mean_intrinsic"] <= 1.0


def test_cleanrl_example_is_reproducible() -> None:
    example = load_example()
    # 256 steps: one finished episode per env, so the mean return is a number
    args = ["--total-timesteps", "256", "--num-envs", "2", "--num-steps", "128"]
    args += ["--update-epochs", "1", "--intrinsic", "count", "--seed", "2"]
    a, b = example.main(args), example.main(args)
    assert a["episodes"] == 2 and math.isfinite(a["mean_return"])
    a.pop("seconds")
    b.pop("seconds")
    assert a == b
