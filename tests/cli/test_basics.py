"""`sgeval --version`, a bare `sgeval`, and the public predictor names."""

from __future__ import annotations

import pytest

import sgeval
from sgeval.cli.main import main


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"sgeval {sgeval.__version__}"


def test_bare_command_prints_help(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: sgeval") and "reproduce" in out and "audit" in out


def test_predictor_classes_are_public() -> None:
    from sgeval.predictors import KRRPredictor, RLSPredictor, SVRPredictor, make_predictor

    assert type(make_predictor("svr")) is SVRPredictor
    assert type(make_predictor("krr")) is KRRPredictor
    assert type(make_predictor("rls")) is RLSPredictor
    with pytest.raises(AttributeError, match="NoSuchPredictor"):
        from sgeval import predictors

        _ = predictors.NoSuchPredictor  # type: ignore[attr-defined]
