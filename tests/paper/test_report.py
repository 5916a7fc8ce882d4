"""Plots, report.md and the side-by-side tables."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from _support.paper_configs import tiny5, tiny9
from sgeval.errors import ConfigError
from sgeval.paper import PAPER_RESULTS, SweepConfig, run_experiment
from sgeval.paper.report import (
    moving_average,
    plot_actions_per_trial,
    plot_prediction_error,
    write_report,
)
from sgeval.paper.tables import markdown_table, table5_markdown, table9_markdown

PNG = b"\x89PNG\r\n\x1a\n"


def test_paper_results_have_the_summary_form() -> None:
    assert PAPER_RESULTS["table5"]["previous"]["small"] == {"mean": 0.9717, "std": 0.0732}
    assert PAPER_RESULTS["table5"]["proposed"]["large"] == {"mean": 0.4630, "std": 0.2974}
    assert PAPER_RESULTS["table9"]["proposed"] == {
        "total_actions_mean": 20069.6,
        "total_actions_std": 462.5,
    }
    assert set(PAPER_RESULTS["table9"]) == {"previous", "prototype", "proposed"}


def test_moving_average_known_answer() -> None:
    x = np.array([2.0, 4.0, 6.0, 8.0])
    np.testing.assert_allclose(moving_average(x, 1), x)
    np.testing.assert_allclose(moving_average(x, 2), [2.0, 3.0, 5.0, 7.0])
    np.testing.assert_allclose(moving_average(x, 10), [2.0, 3.0, 4.0, 5.0])
    with pytest.raises(ConfigError, match="window"):
        moving_average(x, 0)


@given(st.lists(st.floats(-1e3, 1e3), min_size=1, max_size=50), st.integers(1, 60))
def test_moving_average_is_bounded(values: list[float], window: int) -> None:
    ma = moving_average(np.array(values), window)
    assert ma.shape == (len(values),)
    assert np.all(ma >= min(values) - 1e-9) and np.all(ma <= max(values) + 1e-9)


def test_report_table9(tmp_path: Path) -> None:
    res = run_experiment(tiny9(), tmp_path, progress=False)
    files = write_report(res, moving_average_window=3)
    assert set(files) == {"fig12", "routes", "q_heatmaps", "q_traces", "report"}
    for key in ("fig12", "routes"):
        assert files[key].read_bytes()[:8] == PNG
    text = files["report"].read_text()
    assert "79,794.8 ± 93.7" in text  # the paper's number beside ours
    assert "fig12_actions_per_trial.png" in text and "ddof = 1" in text
    with pytest.raises(ConfigError, match="table5"):
        plot_prediction_error(res, tmp_path / "x.png")


def test_report_table5(tmp_path: Path) -> None:
    res = run_experiment(tiny5(), tmp_path, progress=False)
    files = write_report(res)
    assert set(files) == {"fig09", "fig10", "report"}
    assert files["fig10"].read_bytes()[:8] == PNG
    text = files["report"].read_text()
    assert "0.9717 ± 0.0732" in text and "ddof = 0" in text
    with pytest.raises(ConfigError, match="table9"):
        plot_actions_per_trial(res, tmp_path / "x.png")


def test_report_sweep(tmp_path: Path) -> None:
    sweep = SweepConfig(
        experiment="table5", base=tiny5(methods=("proposed",)), grid={"A1": ["additive"]}
    )
    res = run_experiment(sweep, tmp_path, progress=False)
    files = write_report(res)
    text = files["report"].read_text()
    assert "A1=additive" in text and "## Against the paper" in text and "gap_means" in text


def test_side_by_side_tables() -> None:
    t5 = table5_markdown({"proposed": {"small": {"mean": 0.5, "std": 0.25}}})
    assert "| proposed | 0.5000 ± 0.2500 | 0.8330 ± 0.0881 | n/a |" in t5
    t9 = table9_markdown(
        {
            "previous": {
                "total_actions_mean": 1500.0,
                "total_actions_std": None,
                "total_actions_per_seed": [1500],
            }
        }
    )
    assert "| previous | 1,500.0 ± n/a | 79,794.8 ± 93.7 | 1,500 |" in t9
    assert markdown_table(["a"], [[1.5]]).splitlines()[1] == "|--:|"


def test_routes_figure_has_a_legend_of_the_zones(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from sgeval.paper import report

    res = run_experiment(tiny9(), tmp_path, progress=False)
    figures: list[object] = []
    monkeypatch.setattr(report, "save_figure", lambda fig, path, **kw: figures.append(fig))
    report.plot_routes(res, tmp_path / "routes.png")
    (fig,) = figures
    labels = [t.get_text() for legend in fig.legends for t in legend.get_texts()]  # type: ignore[attr-defined]
    assert labels == [
        "wall",
        "small vibration",
        "medium vibration",
        "large vibration",
        "greedy route",
        "start S",
        "goal G",
    ]
