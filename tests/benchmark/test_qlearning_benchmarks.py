"""Tests of the noisy-TV benchmark runner (sgeval.benchmark.run*)."""

from __future__ import annotations

import argparse
import json
import math
import re
import shlex
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st

from sgeval.benchmark import (
    BenchUnit,
    NoisyTVConfig,
    VibrationGridBenchConfig,
    load_benchmark,
    make_bench_units,
    run_bench_unit,
    run_benchmark,
    summarize_bench,
)
from sgeval.benchmark.config import ALL_METHODS, METRICS
from sgeval.benchmark.loop import bench_seeds
from sgeval.benchmark.stats import mean_ci, summarize_metrics
from sgeval.cli.bench import add_bench_parser, bench_config_from_args, run_bench_command
from sgeval.errors import ConfigError, InputError
from sgeval.runs.report import command_line


def tiny_tv(**changes: Any) -> NoisyTVConfig:
    base: dict[str, Any] = {"seeds": 2, "episodes": 2, "max_steps": 12}
    base.update(changes)
    return NoisyTVConfig(**base)


def tiny_grid(**changes: Any) -> VibrationGridBenchConfig:
    base: dict[str, Any] = {"seeds": 2, "trials": 3, "switch_after": 2, "max_steps": 12}
    base.update(changes)
    return VibrationGridBenchConfig(**base)


def _bytes(folder: Path, name: str) -> bytes:
    return (folder / name).read_bytes()


# -- confidence intervals ------------------------------------------------------------------
def test_mean_ci_known_answer() -> None:
    # With 2 degrees of freedom the t quantile has a closed form:
    # t(p, 2) = (2p - 1) / sqrt(2 p (1 - p)), 4.3027 at p = 0.975; s = 1.
    out = mean_ci([1.0, 2.0, 3.0])
    t = 0.95 / math.sqrt(2.0 * 0.975 * 0.025)
    half = t / math.sqrt(3.0)
    assert out["mean"] == 2.0
    assert out["std"] == 1.0
    assert out["n"] == 3
    assert out["ci95"] == pytest.approx([2.0 - half, 2.0 + half], rel=1e-12)


def test_mean_ci_known_answer_ten_seeds() -> None:
    # t(0.975, 9) = 2.262157 (printed t tables); values 0..9: mean 4.5, s = sqrt(55/6).
    out = mean_ci(np.arange(10.0))
    half = 2.262157 * math.sqrt(55.0 / 6.0) / math.sqrt(10.0)
    assert out["ci95"] == pytest.approx([4.5 - half, 4.5 + half], rel=1e-6)


def test_mean_ci_zero_spread_gives_zero_width() -> None:
    assert mean_ci([7.0, 7.0, 7.0])["ci95"] == [7.0, 7.0]


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=2, max_size=30),
    st.floats(0.5, 10.0),
)
def test_mean_ci_is_centred_and_scales(values: list[float], scale: float) -> None:
    out = mean_ci(values)
    lo, hi = out["ci95"]
    assert lo <= out["mean"] <= hi
    assert out["mean"] - lo == pytest.approx(hi - out["mean"], rel=1e-9, abs=1e-6)
    scaled = mean_ci([scale * v for v in values])
    assert scaled["ci95"][1] - scaled["ci95"][0] == pytest.approx(
        scale * (hi - lo), rel=1e-6, abs=1e-3
    )


@pytest.mark.parametrize("values", [[1.0], [], [1.0, math.nan], [[1.0, 2.0]]])
def test_mean_ci_rejects_bad_values(values: Any) -> None:
    with pytest.raises(InputError, match="values"):
        mean_ci(values)


def test_summarize_metrics_names_the_missing_metric() -> None:
    with pytest.raises(InputError, match="'b'"):
        summarize_metrics([{"a": 1.0, "b": 2.0}, {"a": 2.0}], ["a", "b"])


# -- configs -------------------------------------------------------------------------------
BAD_COMMON: list[tuple[str, Any]] = [
    ("methods", ("icm", "bogus")),
    ("methods", ()),
    ("methods", ("icm", "icm")),
    ("methods", "icm"),
    ("seeds", 1),
    ("seeds", 2.0),
    ("seed0", -1),
    ("max_steps", 0),
    ("weight", math.nan),
    ("weight", "1"),
    ("weight_overrides", {"none": 1.0}),
    ("weight_overrides", {"bogus": 1.0}),
    ("weight_overrides", {"icm": "x"}),
    ("weight_overrides", [("icm", 1.0)]),
    ("alpha", 0.0),
    ("alpha", 1.5),
    ("gamma", 1.5),
    ("epsilon", -0.1),
    ("q_init", math.inf),
    ("engine", "sklearn"),
    ("update_every", 0),
    ("normalize_prediction_error", 1),
]


@pytest.mark.parametrize("cls", [NoisyTVConfig, VibrationGridBenchConfig])
@pytest.mark.parametrize(("name", "value"), BAD_COMMON)
def test_config_rejects_bad_field(cls: type, name: str, value: Any) -> None:
    with pytest.raises(ConfigError, match=re.escape(name)):
        cls(**{name: value})


@pytest.mark.parametrize(
    ("cls", "name", "value"),
    [
        (NoisyTVConfig, "episodes", 0),
        (NoisyTVConfig, "episodes", 1.5),
        (VibrationGridBenchConfig, "trials", 0),
        (VibrationGridBenchConfig, "switch_after", 0),
    ],
)
def test_config_rejects_bad_length(cls: type, name: str, value: Any) -> None:
    with pytest.raises(ConfigError, match=name):
        cls(**{name: value})


def test_config_defaults_follow_the_brief() -> None:
    tv, grid = NoisyTVConfig(), VibrationGridBenchConfig()
    assert tv.seeds == 10 and grid.seeds == 5
    assert grid.trials == 800 and grid.switch_after == 400
    for cfg in (tv, grid):
        assert cfg.methods == ALL_METHODS
        assert (cfg.alpha, cfg.gamma, cfg.epsilon) == (0.3, 0.9, 0.01)
        assert cfg.engine == "exact"
        assert cfg.weight == 1.0 and dict(cfg.weight_overrides) == {}


def test_weight_for_uses_overrides_and_zero_for_none() -> None:
    cfg = NoisyTVConfig(weight=0.5, weight_overrides={"rnd": 2.0})
    assert cfg.weight_for("none") == 0.0
    assert cfg.weight_for("rnd") == 2.0
    assert cfg.weight_for("icm") == 0.5
    with pytest.raises(ConfigError, match="method"):
        cfg.weight_for("bogus")


@pytest.mark.parametrize("cls", [NoisyTVConfig, VibrationGridBenchConfig])
def test_config_round_trips_through_dict(cls: Any) -> None:
    cfg = cls.quick(weight_overrides={"icm": 0.5}, methods=("none", "icm"))
    data = json.loads(json.dumps(cfg.to_dict()))
    assert cls.from_dict(data) == cfg
    assert hash(cls.from_dict(data)) == hash(cfg)


def test_quick_variants_are_small_and_overridable() -> None:
    assert NoisyTVConfig.quick().episodes < NoisyTVConfig().episodes
    assert VibrationGridBenchConfig.quick().trials < VibrationGridBenchConfig().trials
    assert NoisyTVConfig.quick(seeds=4).seeds == 4


def test_units_are_in_canonical_order() -> None:
    units = make_bench_units(tiny_tv(methods=("rnd", "none"), seed0=3))
    assert [(u.method, u.seed) for u in units] == [("rnd", 3), ("rnd", 4), ("none", 3), ("none", 4)]
    assert units[0].unit_id == "noisy_tv_rnd_seed3"
    with pytest.raises(ConfigError, match="config"):
        make_bench_units("noisy_tv")  # type: ignore[arg-type]


def test_unit_seeds_extend_the_reproduction_runners_seeds() -> None:
    from sgeval.paper.units import unit_seeds as runner_seeds

    for seed in (0, 7):
        mine = bench_seeds(seed)
        assert (mine.env, mine.agent) == runner_seeds(seed)
        assert mine.module not in (mine.env, mine.agent)


# -- every method on a tiny config -----------------------------------------------------------
@pytest.mark.parametrize("method", ALL_METHODS)
def test_every_method_runs_on_noisy_tv(method: str) -> None:
    cfg = tiny_tv(methods=(method,))
    res = run_bench_unit(BenchUnit(cfg, method, 0))
    trials = res.tables["trials"]
    m = res.meta["metrics"]
    assert trials["actions"].shape == (2,)
    assert np.all((trials["actions"] >= 1) & (trials["actions"] <= 12))
    assert m["total_actions"] == trials["actions"].sum()
    assert 0.0 <= m["tv_fraction"] <= 1.0
    assert m["tv_fraction"] == trials["tv_steps"].sum() / m["total_actions"]
    assert 1 <= m["cells_visited"] <= 67
    assert m["actions_to_first_goal"] <= m["total_actions"]
    if method == "none":
        assert np.all(trials["intrinsic"] == 0.0)
    else:
        assert np.any(trials["intrinsic"] != 0.0)


@pytest.mark.parametrize("method", ["count", "icm", "sge-previous"])
def test_methods_run_on_vibration_grid(method: str) -> None:
    cfg = tiny_grid(methods=(method,))
    res = run_bench_unit(BenchUnit(cfg, method, 1))
    m = res.meta["metrics"]
    acts = res.tables["trials"]["actions"]
    assert m["actions_before_switch"] == acts[:2].sum()
    assert m["actions_after_switch"] == acts[2:].sum()
    assert np.all(res.tables["trials"]["tv_steps"] == 0)


def test_sge_on_the_grid_matches_the_reproduction_runner() -> None:
    # Same seeds, same env, same agent, r = r_task + R: the same trials as Table 9's runner.
    from sgeval.paper import Table9Config, make_units, run_unit

    c9 = Table9Config(methods=("proposed",), seeds=1, trials=3, switch_after=2, max_steps=15)
    ref = run_unit(make_units(c9)[0]).tables["trials"]
    cfg = tiny_grid(methods=("sge-proposed",), max_steps=15)
    mine = run_bench_unit(BenchUnit(cfg, "sge-proposed", 0)).tables["trials"]
    np.testing.assert_array_equal(mine["actions"], ref["actions"])
    np.testing.assert_array_equal(mine["reached_goal"], ref["reached_goal"])
    np.testing.assert_allclose(mine["intrinsic"] / mine["actions"], ref["mean_R"], rtol=1e-12)


def test_censored_first_goal_counts_the_whole_run() -> None:
    # Two episodes of 3 actions cannot reach G 15 actions away.
    res = run_bench_unit(BenchUnit(tiny_tv(max_steps=3), "none", 0))
    assert res.meta["first_goal_action"] is None
    assert res.meta["metrics"]["actions_to_first_goal"] == 6.0
    assert res.meta["metrics"]["reached_goal"] == 0.0
    assert res.meta["metrics"]["goal_rate"] == 0.0


def test_run_bench_unit_rejects_a_non_unit() -> None:
    with pytest.raises(ConfigError, match="unit"):
        run_bench_unit("noisy_tv_none_seed0")  # type: ignore[arg-type]


# -- each setting changes the behaviour ------------------------------------------------------
def _trace(cfg: Any, method: str, seed: int = 0) -> tuple[Any, ...]:
    res = run_bench_unit(BenchUnit(cfg, method, seed))
    t = res.tables["trials"]
    metrics = sorted(res.meta["metrics"].items())
    return (t["actions"].tolist(), t["intrinsic"].tolist(), t["tv_steps"].tolist(), metrics)


@pytest.mark.parametrize(
    ("method", "changes"),
    [
        ("count", {"weight": 3.0}),
        ("count", {"weight_overrides": {"count": 3.0}}),
        ("icm", {"update_every": 3}),
        ("rnd", {"normalize_prediction_error": False}),
        ("none", {"epsilon": 0.5}),
        ("none", {"alpha": 1.0, "episodes": 4}),
        ("none", {"gamma": 0.0, "episodes": 4}),
        ("none", {"q_init": -20.0}),  # r - (1 - gamma) q_init > 0: sticky
        ("none", {"max_steps": 5}),
        ("none", {"episodes": 3}),
    ],
)
def test_changing_a_field_changes_the_run(method: str, changes: dict[str, Any]) -> None:
    base = {"episodes": 2, "max_steps": 12}
    ref = _trace(tiny_tv(**base), method)
    assert _trace(tiny_tv(**{**base, **changes}), method) != ref


def test_engine_reaches_the_sge_predictor() -> None:
    # Running the fast engine would only add its compile time; check where it goes.
    from sgeval.benchmark.loop import make_module

    for engine in ("exact", "fast"):
        params = tiny_tv(engine=engine).unit_params("sge-proposed", 0)
        module = make_module(params, 120, 10, spaces.Discrete(4))
        assert module is not None and module.predictor.engine == engine


def test_changing_the_seed_changes_the_run() -> None:
    assert _trace(tiny_tv(), "rnd", 0) != _trace(tiny_tv(), "rnd", 1)


def test_switch_after_changes_the_grid_run() -> None:
    a = run_bench_unit(BenchUnit(tiny_grid(), "none", 0)).meta["metrics"]
    b = run_bench_unit(BenchUnit(tiny_grid(switch_after=1), "none", 0)).meta["metrics"]
    assert a["actions_before_switch"] != b["actions_before_switch"]


# -- runner: determinism, jobs, resume, schema -------------------------------------------------
RUN_METHODS = ("none", "count", "rnd", "sge-proposed")


def test_two_runs_are_identical(tmp_path: Path) -> None:
    cfg = tiny_tv(methods=RUN_METHODS)
    a = run_benchmark(cfg, tmp_path / "a", progress=False, report=False)
    b = run_benchmark(cfg, tmp_path / "b", progress=False, report=False)
    assert a.summary == b.summary
    for name in ("summary.json", "trials.csv"):
        assert _bytes(tmp_path / "a", name) == _bytes(tmp_path / "b", name)


def test_jobs_one_and_two_give_identical_files(tmp_path: Path) -> None:
    cfg = tiny_tv(methods=("count", "rnd", "sge-proposed"))
    one = run_benchmark(cfg, tmp_path / "one", jobs=1, progress=False, report=False)
    two = run_benchmark(cfg, tmp_path / "two", jobs=2, progress=False, report=False)
    assert one.summary == two.summary
    for name in ("summary.json", "trials.csv"):
        assert _bytes(tmp_path / "one", name) == _bytes(tmp_path / "two", name)


def test_resume_skips_finished_units(tmp_path: Path) -> None:
    cfg = tiny_grid(methods=("none", "count"))
    first = run_benchmark(cfg, tmp_path, progress=False, report=False)
    assert (first.n_run, first.n_skipped) == (4, 0)
    again = run_benchmark(cfg, tmp_path, progress=False, report=False)
    assert (again.n_run, again.n_skipped) == (0, 4)
    (tmp_path / "units" / "vibration_grid_count_seed1.npz").unlink()
    resumed = run_benchmark(cfg, tmp_path, progress=False, report=False)
    assert (resumed.n_run, resumed.n_skipped) == (1, 3)
    assert resumed.summary == first.summary
    assert load_benchmark(tmp_path).summary == first.summary


def test_a_folder_of_another_config_is_refused(tmp_path: Path) -> None:
    run_benchmark(tiny_grid(methods=("none",)), tmp_path, progress=False, report=False)
    with pytest.raises(ConfigError, match="trials"):
        run_benchmark(tiny_grid(methods=("none",), trials=4), tmp_path, progress=False)


def test_load_benchmark_refuses_unfinished_and_foreign_folders(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"config\.json"):
        load_benchmark(tmp_path)
    run_benchmark(tiny_grid(methods=("none",)), tmp_path, progress=False, report=False)
    (tmp_path / "units" / "vibration_grid_none_seed0.npz").unlink()
    with pytest.raises(ConfigError, match="unfinished"):
        load_benchmark(tmp_path)


def test_summary_schema_and_report(tmp_path: Path) -> None:
    cfg = tiny_tv(methods=("none", "count"), seeds=3)
    res = run_benchmark(cfg, tmp_path, progress=False)
    data = json.loads((tmp_path / "summary.json").read_text())
    assert data == res.summary
    assert list(data) == ["noisy_tv", "built_from"]  # built_from: the units used (issue 11)
    assert list(data["noisy_tv"]) == ["none", "count"]
    for per in data["noisy_tv"].values():
        assert list(per) == list(METRICS["noisy_tv"])
        for stats in per.values():
            lo, hi = stats["ci95"]
            assert lo <= stats["mean"] <= hi
            assert stats["n"] == 3 and len(stats["per_seed"]) == 3
            assert stats["mean"] == pytest.approx(np.mean(stats["per_seed"]))
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["experiment"] == "noisy_tv"
    assert "git_commit" in config and "numpy" in config["versions"]
    assert [u["unit_id"] for u in config["units"]][:1] == ["noisy_tv_none_seed0"]
    for name in ("report.md", "bench_metrics.png", "bench_actions.png", "trials.csv"):
        assert (tmp_path / name).stat().st_size > 0
    assert "95%" in (tmp_path / "report.md").read_text()


def test_summarize_bench_names_missing_units() -> None:
    cfg = tiny_tv(methods=("none",))
    res = run_bench_unit(BenchUnit(cfg, "none", 0))
    with pytest.raises(ConfigError, match="seed"):
        summarize_bench(cfg, [res])


def test_run_benchmark_rejects_bad_arguments(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="jobs"):
        run_benchmark(tiny_tv(), tmp_path, jobs=0)
    with pytest.raises(ConfigError, match="progress"):
        run_benchmark(tiny_tv(), tmp_path, progress=1)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="config"):
        run_benchmark({"seeds": 2}, tmp_path)  # type: ignore[arg-type]


# -- command line ---------------------------------------------------------------------------
def _parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="sgeval")
    add_bench_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(argv)


def test_cli_builds_the_config_quick_first_then_options() -> None:
    args = _parse(["bench", "noisy-tv", "--out", "x", "--quick", "--seeds", "4"])
    cfg = bench_config_from_args(args)
    assert cfg == NoisyTVConfig.quick(seeds=4)
    args = _parse(
        shlex.split(
            "bench vibration-grid --out x --trials 20 --methods none icm --weight-override icm=0.5 "
            "--switch-after 10 --engine fast"
        )
    )
    cfg = bench_config_from_args(args)
    assert isinstance(cfg, VibrationGridBenchConfig)
    assert (cfg.trials, cfg.switch_after, cfg.engine) == (20, 10, "fast")
    assert cfg.methods == ("none", "icm") and cfg.weight_for("icm") == 0.5


def test_cli_rejects_bad_option_values() -> None:
    with pytest.raises(SystemExit):
        _parse(["bench", "noisy-tv", "--out", "x", "--weight-override", "none=1"])
    with pytest.raises(SystemExit):
        _parse(["bench", "noisy-tv", "--out", "x", "--episodes", "0"])


def test_cli_runs_and_reports(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["bench", "vibration-grid", "--out", str(tmp_path)]
    argv += shlex.split(
        "--seeds 2 --trials 2 --switch-after 1 --max-steps 5 --methods none --no-progress"
    )
    assert run_bench_command(_parse(argv)) == 0
    out = capsys.readouterr().out
    assert "total_actions" in out and "summary.json" in out
    # the command of config.json's argv (here pytest's: the run started in this process)
    command = command_line(tmp_path)
    assert command is not None and f"Command: `{command}`" in (tmp_path / "report.md").read_text()
    bad = ["bench", "noisy-tv", "--out", str(tmp_path / "b"), "--seeds", "1", "--no-progress"]
    with pytest.raises(SystemExit):
        _parse(bad)  # the flag's range comes from the config's constraint
    assert "--seeds: seeds must be >= 2" in capsys.readouterr().err
    other = [*argv[:-1], "--seeds", "3", "--no-progress"]
    assert run_bench_command(_parse(other)) == 2  # a folder of another config: one line
    assert "different configuration" in capsys.readouterr().err
