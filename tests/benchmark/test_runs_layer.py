"""The benchmarks on the runs layer: per-episode progress from workers, the Ray backend,
the shared option checks, and one loader for every benchmark folder."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from sgeval.benchmark import (
    NoisyTVConfig,
    VibrationGridBenchConfig,
    load_benchmark,
    make_bench_units,
    run_bench_unit,
    run_benchmark,
)
from sgeval.errors import ConfigError
from sgeval.paper import run_experiment
from sgeval.runs import RunResult
from sgeval.runs.progress import ProgressFile, read_progress


def _tiny(**changes: Any) -> VibrationGridBenchConfig:
    base: dict[str, Any] = {
        "seeds": 2,
        "trials": 3,
        "switch_after": 2,
        "max_steps": 12,
        "methods": ("none", "count"),
    }
    return VibrationGridBenchConfig(**{**base, **changes})


def test_a_unit_reports_every_episode_and_the_report_changes_nothing() -> None:
    unit = make_bench_units(_tiny())[1]
    calls: list[tuple[str, int, bool]] = []
    reported = run_bench_unit(
        unit, report=lambda uid, done, final=False: calls.append((uid, done, final))
    )
    plain = run_bench_unit(unit)
    assert calls == [(unit.unit_id, k, k == 3) for k in (1, 2, 3)]
    for col, values in plain.tables["trials"].items():
        assert reported.tables["trials"][col].tolist() == values.tolist()


def test_the_progress_file_a_worker_writes_reads_back(tmp_path: Path) -> None:
    unit = make_bench_units(_tiny())[0]
    run_bench_unit(unit, report=ProgressFile(tmp_path))
    assert read_progress(tmp_path, [unit.unit_id]) == {unit.unit_id: 3}


def test_two_jobs_with_the_episode_bar_give_the_same_folder(tmp_path: Path) -> None:
    cfg = _tiny()
    one = run_benchmark(cfg, tmp_path / "one", progress=False, report=False)
    two = run_benchmark(cfg, tmp_path / "two", jobs=2, progress=True, report=False)
    assert isinstance(two, RunResult) and two.kind == "vibration_grid"
    assert (tmp_path / "one" / "trials.csv").read_bytes() == (
        tmp_path / "two" / "trials.csv"
    ).read_bytes()
    assert one.summary == two.summary
    assert not list((tmp_path / "two" / "units").glob(".tmp-progress-*"))  # removed when saved


def test_ray_backend_equals_local(tmp_path: Path) -> None:
    ray = pytest.importorskip("ray")
    cfg = _tiny(seeds=2, methods=("count",))
    local = run_benchmark(cfg, tmp_path / "local", progress=False, report=False)
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        remote = run_benchmark(cfg, tmp_path / "ray", backend="ray", progress=False, report=False)
    finally:
        ray.shutdown()
    assert remote.summary == local.summary
    assert (tmp_path / "ray" / "trials.csv").read_bytes() == (
        tmp_path / "local" / "trials.csv"
    ).read_bytes()


@pytest.mark.parametrize(
    ("options", "field"),
    [
        ({"jobs": 0}, "jobs"),
        ({"backend": "slurm"}, "backend"),
        ({"address": "auto"}, "address"),
        ({"progress": 1}, "progress"),
        ({"report": "yes"}, "report"),
        ({"allow_code_change": None}, "allow_code_change"),
    ],
)
def test_bad_options_are_refused_before_anything_is_written(
    tmp_path: Path, options: dict[str, Any], field: str
) -> None:
    with pytest.raises(ConfigError, match=field):
        run_benchmark(_tiny(), tmp_path / "out", **options)
    assert not (tmp_path / "out").exists()


def test_each_loader_refuses_the_other_products_folder(tmp_path: Path) -> None:
    from _support.paper_configs import tiny9

    run_experiment(tiny9(seeds=1, methods=("proposed",)), tmp_path / "paper", progress=False)
    with pytest.raises(ConfigError, match="not a benchmark"):
        load_benchmark(tmp_path / "paper")
    run_benchmark(
        NoisyTVConfig(seeds=2, episodes=1, max_steps=5, methods=("none",)),
        tmp_path / "bench",
        progress=False,
        report=False,
    )
    from sgeval.paper import load_experiment

    with pytest.raises(ConfigError, match="not an experiment"):
        load_experiment(tmp_path / "bench")
    assert load_benchmark(tmp_path / "bench").kind == "noisy_tv"
