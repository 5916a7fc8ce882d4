"""Table 9 over the family of dynamic grids: the ``layout`` field, axis and CLI flag."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sgeval.cli import main
from sgeval.envs.layouts import GRID_LAYOUT_A, GRID_LAYOUT_B, generate_dynamic_pair
from sgeval.errors import ConfigError
from sgeval.paper import SweepConfig, Table5Config, Table9Config, with_readings
from sgeval.paper.config import config_from_dict
from sgeval.paper.readings import AXES, canonical_reading, describe_register
from sgeval.paper.tables import sweep_markdown, sweep_rows
from sgeval.paper.units import make_grid, make_units

TINY = [
    "--trials", "2", "--switch-after", "1", "--seeds", "1", "--max-steps", "20",
    "--predictor", "last", "--methods", "previous", "--jobs", "1", "--no-progress",
]  # fmt: skip


def _rows(seed: int) -> tuple[tuple[str, ...], ...]:
    return tuple(lay.rows for lay in generate_dynamic_pair(seed))


def test_layout_seed_fills_the_layouts_and_round_trips() -> None:
    cfg = Table9Config(layout="seed-3")
    assert cfg.layouts == _rows(3)
    assert [lay.rows for lay in make_grid(cfg).layouts] == list(_rows(3))
    data = json.loads(json.dumps(cfg.to_dict()))
    assert data["layout"] == "seed-3" and data["layouts"] == [list(r) for r in _rows(3)]
    back = Table9Config.from_dict(data)
    assert back == cfg and back.to_dict() == cfg.to_dict()
    assert config_from_dict("table9", data) == cfg
    # Other spellings name the same pair.
    assert Table9Config(layout="3") == Table9Config(layout=3) == cfg  # type: ignore[arg-type]
    assert Table9Config(layout="3", layouts=_rows(3)) == cfg


def test_named_layouts_and_none() -> None:
    assert Table9Config().layout is None and Table9Config().layouts is None
    default = Table9Config(layout="default")
    assert default.layouts == (GRID_LAYOUT_A, GRID_LAYOUT_B)
    for name in ("variant-never-wall", "variant-corridor-start"):
        cfg = Table9Config(layout=name)
        assert cfg.layouts is not None and Table9Config.from_dict(cfg.to_dict()) == cfg
    # Changing the name through replace needs layouts=None (with_readings does that).
    with pytest.raises(ConfigError, match="layouts do not match layout 'seed-4'"):
        Table9Config(layout="seed-3").replace(layout="seed-4")
    assert Table9Config(layout="seed-3").replace(layout="seed-4", layouts=None).layouts == _rows(4)


@pytest.mark.parametrize("bad", ["seed-x", "nope", -2, 1.5, ""])
def test_bad_layout_names(bad: object) -> None:
    with pytest.raises(ConfigError, match="layout"):
        Table9Config(layout=bad)  # type: ignore[arg-type]


def test_layout_axis_in_readings() -> None:
    cfg = with_readings(Table9Config(), {"layout": "7", "A12": "weight-0.5"})
    assert (cfg.layout, cfg.sge_weight) == ("seed-7", 0.5)
    assert cfg.layouts == _rows(7)
    # Moving from one pair to another refills the rows.
    assert with_readings(cfg, {"layout": "default"}).layouts == (GRID_LAYOUT_A, GRID_LAYOUT_B)
    assert with_readings(Table5Config(), {"layout": "3"}) == Table5Config()  # Table 9 only
    assert canonical_reading("layout", "3") == "seed-3"
    assert canonical_reading("A7", "ar-3") == "ar-3"
    with pytest.raises(ConfigError, match="layout"):
        canonical_reading("layout", "bogus")
    assert "layout" in AXES and "layout" in describe_register()


def test_sweep_over_layouts_has_distinct_units() -> None:
    base = Table9Config.quick(seeds=1, methods=("previous",), predictor="last")
    sweep = SweepConfig(
        experiment="table9",
        base=base,
        grid=(
            ("layout", ("default", "3", "variant-never-wall")),
            ("A12", ("add", "weight-0.5")),
        ),
    )
    assert sweep.grid[0] == ("layout", ("default", "seed-3", "variant-never-wall"))
    units = make_units(sweep)
    ids = [u.unit_id for u in units]
    assert len(ids) == len(set(ids)) == 6
    assert "table9_previous_seed0_layout-seed-3_A12-add" in ids
    assert {u.config.layout for u in units} == {"default", "seed-3", "variant-never-wall"}
    assert SweepConfig.from_dict(json.loads(json.dumps(sweep.to_dict()))) == sweep
    with pytest.raises(ConfigError, match="repeats"):
        SweepConfig(experiment="table9", base=base, grid=(("layout", ("3", "seed-3")),))
    with pytest.raises(ConfigError, match="does not apply"):
        SweepConfig(experiment="table5", grid=(("layout", ("3",)),))


def test_cli_layout_seed_builds_the_config_and_resumes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["reproduce", "table9", "--out", str(tmp_path), "--layout-seed", "3", *TINY]) == 0
    out = capsys.readouterr().out
    assert "layout seed-3" in out
    cfg = json.loads((tmp_path / "config.json").read_text())["config"]
    assert cfg["layout"] == "seed-3"
    assert cfg["layouts"] == [list(r) for r in _rows(3)]
    assert main(["reproduce", "table9", "--out", str(tmp_path), "--layout-seed", "3", *TINY]) == 0
    assert "1 already finished, 0 run" in capsys.readouterr().out
    # A different layout in the same folder is refused, not mixed in.
    assert main(["reproduce", "table9", "--out", str(tmp_path), "--layout-seed", "4", *TINY]) == 2


def test_cli_sweep_over_layouts_labels_rows(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["sweep", "--experiment", "table9", "--out", str(tmp_path), "--grid"]
    assert main([*args, "layout=default,5", *TINY]) == 0
    out = capsys.readouterr().out
    assert "| option_set | layout | method |" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    rows = sweep_rows(summary["sweep"])
    assert [r["layout"] for r in rows] == ["default", "seed-5"]
    assert [r["option_set"] for r in rows] == ["layout=default", "layout=seed-5"]
    assert "seed-5" in sweep_markdown(rows)
