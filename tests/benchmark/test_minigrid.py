"""The MiniGrid benchmark's pieces: the noisy-TV tile, the metrics, one tiny unit."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from _support.threads import one_torch_thread  # noqa: F401  (autouse fixture)

pytest.importorskip("minigrid")
pytest.importorskip("stable_baselines3")

from sgeval.benchmark import load_benchmark, run_benchmark
from sgeval.benchmark.minigrid import (
    MiniGridBenchConfig,
    MiniGridUnit,
    NoisyTVTile,
    episode_metrics,
    run_minigrid_unit,
    summarize_minigrid,
    unit_metrics,
)
from sgeval.cli import main
from sgeval.errors import ConfigError
from sgeval.runs import UnitResult

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def test_noisy_tv_tile_is_redrawn_every_step_while_in_view() -> None:
    env = NoisyTVTile(gym.make("MiniGrid-Empty-5x5-v0"), cell=(1, 2))
    plain = gym.make("MiniGrid-Empty-5x5-v0")
    obs, _ = env.reset(seed=0)
    ref, _ = plain.reset(seed=0)
    where = env.unwrapped.relative_coords(1, 2)
    assert where is not None  # the agent starts at (1, 1) facing right: (1, 2) is in view
    seen = {tuple(obs["image"][where])}
    for _ in range(6):
        obs, *_ = env.step(6)  # "done": a no-op, the agent stays put
        ref, *_ = plain.step(6)
        seen.add(tuple(obs["image"][where]))
        mask = np.ones(obs["image"].shape[:2], dtype=bool)
        mask[where] = False
        np.testing.assert_array_equal(obs["image"][mask], ref["image"][mask])  # only the tile
    assert len(seen) > 2


def test_episode_metrics_known_answers() -> None:
    ends = [(100, False), (200, False), (300, True), (400, True), (900, True)]
    out = episode_metrics(ends, frames=1000, threshold=0.6, window=3)
    assert out == {"success_rate": 1.0, "frames_to_threshold": 400.0, "episodes": 5.0}
    never = episode_metrics([(100, False)], frames=1000, threshold=0.5, window=5)
    assert never["frames_to_threshold"] == 1000.0 and never["success_rate"] == 0.0


def test_episode_metrics_need_a_full_window() -> None:
    # a lucky first episode is no success rate of the last 3 episodes
    ends = [(100, True), (200, False), (300, False), (400, True), (500, True), (600, True)]
    out = episode_metrics(ends, frames=1000, threshold=0.8, window=3)
    assert out["frames_to_threshold"] == 600.0
    assert (
        episode_metrics(ends[:2], frames=1000, threshold=0.5, window=3)["frames_to_threshold"]
        == 1000.0
    )  # two episodes only: censored at the budget
    # window 1: every episode end is a full window
    assert episode_metrics(ends, frames=1000, threshold=1.0, window=1)["frames_to_threshold"] == 100


def test_episode_metrics_ignore_episodes_past_the_budget() -> None:
    # SB3 finishes its last rollout: episodes may end after the budget of 1,000 frames
    ends = [(850, False), (900, False), (1000, False), (1100, True), (1200, True)]
    out = episode_metrics(ends, frames=1000, threshold=0.5, window=2)
    assert out == {"success_rate": 0.0, "frames_to_threshold": 1000.0, "episodes": 3.0}


def test_summary_recomputes_the_metrics_from_the_episode_ends() -> None:
    cfg = MiniGridBenchConfig.smoke(frames=1000, window=2, threshold=0.5, seeds=2)
    ends = {"frame": np.array([300, 900, 1100]), "success": np.array([True, True, True])}
    stale = {"success_rate": 0.5, "frames_to_threshold": 1.0, "episodes": 9.0}
    results = [
        UnitResult(
            unit_id=f"u{seed}",
            experiment="minigrid",
            method=arm,
            seed=seed,
            options=(("env", env),),
            tables={"episodes": ends},
            meta={"metrics": stale, "seconds": 1.0},
        )
        for env in cfg.envs
        for arm in cfg.arms
        for seed in cfg.seed_list
    ]
    assert unit_metrics(cfg, results[0]) == {
        "success_rate": 1.0,
        "frames_to_threshold": 900.0,
        "episodes": 2.0,
    }
    cell = summarize_minigrid(cfg, results)["minigrid"][cfg.envs[0]][cfg.arms[0]]
    assert cell["frames_to_threshold"]["per_seed"] == [900.0, 900.0]
    assert cell["success_rate"]["per_seed"] == [1.0, 1.0]


def test_config_validation_names_the_field() -> None:
    with pytest.raises(ConfigError, match="arms"):
        MiniGridBenchConfig(arms=("sge",))
    with pytest.raises(ConfigError, match="frames"):
        MiniGridBenchConfig(frames=10)


def _tiny(**changes: object) -> MiniGridBenchConfig:
    return MiniGridBenchConfig.smoke(frames=256, n_envs=2, n_steps=64, **changes)


@pytest.mark.parametrize("arm", ["count", "sge-proposed"])
def test_one_tiny_unit_runs(arm: str) -> None:
    cfg = _tiny()
    out = run_minigrid_unit(MiniGridUnit(cfg, "doorkey-tv", arm, 0))
    metrics = out.meta["metrics"]
    assert 0.0 <= metrics["success_rate"] <= 1.0
    assert 0 < metrics["frames_to_threshold"] <= 256
    frames = out.tables["episodes"]["frame"]
    assert len(frames) == metrics["episodes"] and np.all(np.diff(frames) >= 0)


def test_same_seed_same_unit() -> None:
    unit = MiniGridUnit(_tiny(), "doorkey", "count", 3)
    a, b = run_minigrid_unit(unit), run_minigrid_unit(unit)
    for col in ("frame", "success"):
        np.testing.assert_array_equal(a.tables["episodes"][col], b.tables["episodes"][col])
    assert a.meta["metrics"] == b.meta["metrics"]


def test_benchmark_folder_resumes_and_refuses_another_config(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = _tiny(arms=("none",), envs=("doorkey",))
    first = run_benchmark(cfg, tmp_path, progress=False)
    assert (first.n_run, first.n_skipped) == (2, 0)
    files = sorted(p.name for p in (tmp_path / "units").iterdir())
    assert files == ["minigrid_doorkey_none_seed0.npz", "minigrid_doorkey_none_seed1.npz"]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [b["unit_id"] for b in summary["built_from"]] == [f[:-4] for f in files]
    per_seed = summary["minigrid"]["doorkey"]["none"]["success_rate"]["per_seed"]
    assert per_seed == [r.meta["metrics"]["success_rate"] for r in first.results]
    assert load_benchmark(tmp_path).summary == first.summary == summary
    (tmp_path / "units" / files[1]).unlink()  # a killed run: one unit missing
    again = run_benchmark(cfg, tmp_path, progress=False)
    assert (again.n_run, again.n_skipped) == (1, 1)
    assert again.summary == first.summary
    sessions = json.loads((tmp_path / "config.json").read_text())["sessions"]
    assert len(sessions) == 2
    assert main(["report", str(tmp_path)]) == 0  # redrawn from the checked unit files
    printed = capsys.readouterr().out
    assert "doorkey" in printed and f"report: {tmp_path / 'report.md'}" in printed
    report = (tmp_path / "report.md").read_text()
    assert "| doorkey | none |" in report and "cannot be decided" in report
    with pytest.raises(ConfigError, match="frames"):
        run_benchmark(replace(cfg, frames=512), tmp_path, progress=False)


def test_benchmark_rejects_bad_arguments_before_writing(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="jobs"):
        run_benchmark(_tiny(), tmp_path / "a", jobs=0)
    with pytest.raises(ConfigError, match="config"):
        run_benchmark({"frames": 1}, tmp_path / "b")  # type: ignore[arg-type]
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def _cell(mean: float, lo: float, hi: float, per_seed: list[float]) -> dict[str, object]:
    return {"mean": mean, "ci95": [lo, hi], "per_seed": per_seed}


def _table(tv_sge: tuple[float, float], tv_icm: tuple[float, float]) -> dict[str, object]:
    rate = _cell(0.5, 0.4, 0.6, [0.5, 0.5])
    return {
        "doorkey": {
            "none": {"success_rate": rate, "frames_to_threshold": _cell(500, 400, 600, [1, 2])},
            "sge-proposed": {
                "success_rate": rate,
                "frames_to_threshold": _cell(650, 550, 750, [600, 1000]),
            },
        },
        "doorkey-tv": {
            "sge-proposed": {
                "success_rate": rate,
                "frames_to_threshold": _cell(sum(tv_sge) / 2, *tv_sge, [1, 2]),
            },
            "icm": {
                "success_rate": rate,
                "frames_to_threshold": _cell(sum(tv_icm) / 2, *tv_icm, [1, 2]),
            },
            "rnd": {
                "success_rate": rate,
                "frames_to_threshold": _cell(900, 850, 950, [1, 2]),
            },
        },
    }


def test_minigrid_criterion_known_answers() -> None:
    from sgeval.benchmark.report import criterion_verdict, minigrid_criterion, minigrid_markdown

    met = minigrid_criterion(_table((100.0, 200.0), (300.0, 400.0)))
    assert [part.met for part in met] == [True, True, True]
    assert criterion_verdict(met) == "met"
    assert met[0].markdown() == (
        "- doorkey-tv, sge-proposed faster than icm with non-overlapping intervals "
        "([100.0, 200.0] against [300.0, 400.0]): met"
    )
    # intervals that touch overlap: not met against icm; doorkey part unchanged
    touching = minigrid_criterion(_table((100.0, 300.0), (300.0, 400.0)))
    assert [part.met for part in touching] == [False, True, True]
    assert criterion_verdict(touching) == "not met"
    assert touching[0].markdown().endswith(": not met")
    missing = minigrid_criterion({"doorkey": {}})
    assert [part.met for part in missing] == [None, None, None]
    assert all(part.markdown().endswith(": cannot be decided") for part in missing)
    assert criterion_verdict(missing) == "not met"
    assert criterion_verdict([]) == "not met"
    # one seed reached the budget of 1,000 frames in doorkey/sge-proposed: 1 of 2 reached
    md = minigrid_markdown(_table((100.0, 200.0), (300.0, 400.0)), frames=1000)
    assert "| doorkey | sge-proposed | 0.500 [0.400, 0.600] | 650.0 [550.0, 750.0] | 1 / 2 |" in md
