"""The runner: determinism, parallelism, resume (also after SIGKILL/SIGINT), Ray, files."""

from __future__ import annotations

import gzip
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from _support.paper_configs import tiny5, tiny9
from _support.procs import alive, children
from sgeval.errors import ConfigError
from sgeval.paper import (
    SweepConfig,
    Table5Config,
    Table9Config,
    load_experiment,
    run_experiment,
)

RESULT_FILES = ("trials.csv", "summary.json")


def _bytes(folder: Path, names: tuple[str, ...] = RESULT_FILES) -> dict[str, bytes]:
    return {n: (folder / n).read_bytes() for n in names}


def test_same_seed_same_files(tmp_path: Path, cfg9: Table9Config) -> None:
    a = run_experiment(cfg9, tmp_path / "a", progress=False)
    b = run_experiment(cfg9, tmp_path / "b", progress=False)
    assert _bytes(tmp_path / "a") == _bytes(tmp_path / "b")
    assert a.summary == b.summary
    c = run_experiment(cfg9.replace(seed0=5), tmp_path / "c", progress=False)
    assert c.summary != a.summary


def test_jobs_1_and_2_identical(tmp_path: Path, cfg5: Table5Config, cfg9: Table9Config) -> None:
    for name, cfg in (("t9", cfg9), ("t5", cfg5)):
        run_experiment(cfg, tmp_path / f"{name}-1", jobs=1, progress=False)
        run_experiment(cfg, tmp_path / f"{name}-2", jobs=2, progress=False)
    assert _bytes(tmp_path / "t9-1") == _bytes(tmp_path / "t9-2")
    names = (*RESULT_FILES, "inputs.csv.gz", "actions.csv.gz")
    assert _bytes(tmp_path / "t5-1", names) == _bytes(tmp_path / "t5-2", names)


def test_summary_schema_table9(tmp_path: Path, cfg9: Table9Config) -> None:
    res = run_experiment(cfg9, tmp_path, progress=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary == res.summary  # the whole file, built_from included
    assert [b["unit_id"] for b in summary.pop("built_from")] == [u.unit_id for u in res.units]
    assert list(summary) == ["table9"]
    assert list(summary["table9"]) == list(cfg9.methods)
    for method, s in summary["table9"].items():
        assert set(s) == {"total_actions_mean", "total_actions_std", "total_actions_per_seed"}
        per_seed = [
            int(res.result(method, seed).tables["trials"]["actions"].sum()) for seed in (0, 1)
        ]
        assert s["total_actions_per_seed"] == per_seed
        assert s["total_actions_mean"] == pytest.approx(np.mean(per_seed))
        assert s["total_actions_std"] == pytest.approx(np.std(per_seed, ddof=1))  # ddof 1


def test_summary_std_is_null_with_one_seed(tmp_path: Path) -> None:
    res = run_experiment(tiny9(seeds=1, methods=("proposed",)), tmp_path, progress=False)
    assert res.summary["table9"]["proposed"]["total_actions_std"] is None
    assert (
        json.loads((tmp_path / "summary.json").read_text())["table9"]["proposed"][
            "total_actions_std"
        ]
        is None
    )


def test_summary_schema_table5(tmp_path: Path, cfg5: Table5Config) -> None:
    res = run_experiment(cfg5, tmp_path, progress=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert list(summary) == ["table5", "built_from"]
    inputs = res.table("inputs")
    for method in cfg5.methods:
        assert list(summary["table5"][method]) == ["small", "medium", "large"]
        for letter, name in (("s", "small"), ("m", "medium"), ("l", "large")):
            sel = inputs["E"][(inputs["method"] == method) & (inputs["vibration"] == letter)]
            assert summary["table5"][method][name]["mean"] == pytest.approx(sel.mean())
            assert summary["table5"][method][name]["std"] == pytest.approx(sel.std(ddof=0))
    # A15: averaging EP instead
    ep = run_experiment(cfg5.replace(average="EP"), tmp_path / "ep", progress=False)
    sel = inputs["EP"][(inputs["method"] == "proposed") & (inputs["vibration"] == "l")]
    assert ep.summary["table5"]["proposed"]["large"]["mean"] == pytest.approx(sel.mean())


def test_csv_files_hold_every_row(tmp_path: Path, cfg5: Table5Config, cfg9: Table9Config) -> None:
    run_experiment(cfg9, tmp_path / "t9", progress=False)
    lines = (tmp_path / "t9" / "trials.csv").read_text().splitlines()
    assert lines[0].split(",")[:5] == ["option_set", "method", "seed", "trial", "layout"]
    assert len(lines) == 1 + 3 * 2 * 8
    run_experiment(cfg5, tmp_path / "t5", progress=False)
    with gzip.open(tmp_path / "t5" / "inputs.csv.gz", "rt") as fh:
        rows = fh.read().splitlines()
    assert rows[0].split(",")[3:] == [
        "cell", "vibration", "action", "input", "psi", "f", "D", "dG",
        "ES", "EP", "ET", "EC", "EF", "E",
    ]  # fmt: skip
    assert len(rows) == 1 + 3 * 10 * 100


def test_config_json_contents(tmp_path: Path, cfg9: Table9Config) -> None:
    run_experiment(cfg9, tmp_path, progress=False)
    data = json.loads((tmp_path / "config.json").read_text())
    assert data["experiment"] == "table9"
    assert Table9Config.from_dict(data["config"]) == cfg9
    for pkg in ("python", "numpy", "scipy", "scikit-learn", "numba", "gymnasium", "sgeval"):
        assert data["versions"][pkg], pkg
    assert "git_commit" in data
    assert data["git_commit"] is None or len(data["git_commit"]) == 40
    assert data["units"][0]["unit_id"] == "table9_previous_seed0_base"
    # the same seed gives every method the same derived seeds
    by_seed = {}
    for u in data["units"]:
        by_seed.setdefault(u["seed"], set()).add((u["env_seed"], u["agent_seed"]))
    assert all(len(v) == 1 for v in by_seed.values())


def test_resume_skips_finished_units(tmp_path: Path, cfg9: Table9Config) -> None:
    first = run_experiment(cfg9, tmp_path, progress=False)
    assert (first.n_run, first.n_skipped) == (6, 0)
    before = _bytes(tmp_path)
    (tmp_path / "units" / "table9_proposed_seed1_base.npz").unlink()
    (tmp_path / "trials.csv").unlink()
    again = run_experiment(cfg9, tmp_path, progress=False)
    assert (again.n_run, again.n_skipped) == (1, 5)
    assert _bytes(tmp_path) == before


def test_resume_reruns_a_corrupt_unit_and_ignores_temp_files(
    tmp_path: Path, cfg9: Table9Config
) -> None:
    run_experiment(cfg9, tmp_path, progress=False)
    before = _bytes(tmp_path)
    (tmp_path / "units" / "table9_previous_seed0_base.npz").write_bytes(b"not a zip")
    (tmp_path / "units" / ".tmp-table9_previous_seed1_base.npz-123").write_bytes(b"partial")
    again = run_experiment(cfg9, tmp_path, progress=False)
    assert again.n_run == 1
    assert _bytes(tmp_path) == before
    assert not list((tmp_path / "units").glob(".tmp-*"))


def test_refuses_a_folder_of_another_config(tmp_path: Path, cfg9: Table9Config) -> None:
    run_experiment(cfg9, tmp_path, progress=False)
    with pytest.raises(ConfigError, match="trials"):
        run_experiment(cfg9.replace(trials=9), tmp_path, progress=False)
    with pytest.raises(ConfigError, match="experiment"):
        run_experiment(tiny5(), tmp_path, progress=False)
    (tmp_path / "config.json").write_text("{broken")
    with pytest.raises(ConfigError, match=r"config\.json"):
        run_experiment(cfg9, tmp_path, progress=False)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"jobs": 0}, "jobs"),
        ({"backend": "dask"}, "backend"),
        ({"address": "auto"}, "address"),
        ({"progress": "yes"}, "progress"),
    ],
)
def test_bad_runner_arguments(tmp_path: Path, cfg9: Table9Config, kwargs: dict, field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        run_experiment(cfg9, tmp_path, **kwargs)
    with pytest.raises(ConfigError, match="config"):
        run_experiment("table9", tmp_path)  # type: ignore[arg-type]


def test_unavailable_predictor_fails_before_running(
    tmp_path: Path, cfg9: Table9Config, monkeypatch: pytest.MonkeyPatch
) -> None:
    from sgeval import predictors

    monkeypatch.setitem(predictors.PREDICTORS, "last", ("sgeval.no_such_module", "X"))
    with pytest.raises(ConfigError, match="not available"):
        run_experiment(cfg9, tmp_path, progress=False)
    assert not (tmp_path / "config.json").exists()


_CHILD = """
import json, sys
from sgeval.paper import Table9Config, run_experiment
cfg = Table9Config.from_dict(json.loads(sys.argv[1]))
run_experiment(cfg, sys.argv[2], jobs=int(sys.argv[3]), progress=False)
"""


def _finished_units(out: Path) -> list[Path]:
    return list((out / "units").glob("*.npz")) if (out / "units").exists() else []


@pytest.mark.parametrize(
    ("sig", "jobs"), [(signal.SIGKILL, 1), (signal.SIGKILL, 2), (signal.SIGINT, 2)]
)
def test_resume_after_kill(tmp_path: Path, sig: signal.Signals, jobs: int) -> None:
    cfg = tiny9(trials=15, max_steps=50, epsilon=0.3)  # 6 units of ~0.1 s each
    ref = run_experiment(cfg, tmp_path / "ref", progress=False)
    out = tmp_path / "killed"
    proc = subprocess.Popen(
        [sys.executable, "-c", _CHILD, json.dumps(cfg.to_dict()), str(out), str(jobs)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 60
        while not _finished_units(out):
            assert proc.poll() is None, "the child finished before a unit file appeared"
            assert time.monotonic() < deadline
            time.sleep(0.005)
        workers = children(proc.pid) if jobs > 1 and Path("/proc").exists() else []
        proc.send_signal(sig)
        proc.wait(timeout=30)
        # the pool workers do not outlive their parent, even one killed with SIGKILL
        deadline = time.monotonic() + 20
        while any(alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not [w for w in workers if alive(w)], "orphaned pool workers"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    finished = len(_finished_units(out))
    assert 1 <= finished < 6, finished  # it really was interrupted mid-run
    assert not (out / "summary.json").exists()
    # the child computed its own code state: the shared tree may have changed meanwhile
    resumed = run_experiment(cfg, out, progress=False, allow_code_change=True)
    assert resumed.n_skipped == finished and resumed.n_run == 6 - finished
    assert _bytes(out) == _bytes(tmp_path / "ref")
    assert resumed.summary == ref.summary


def test_ray_backend_equals_local(tmp_path: Path) -> None:
    ray = pytest.importorskip("ray")
    cfg = tiny9(seeds=1, methods=("prototype", "proposed"))
    local = run_experiment(cfg, tmp_path / "local", progress=False)
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        remote = run_experiment(cfg, tmp_path / "ray", backend="ray", progress=False)
        assert ray.is_initialized()  # the runner leaves a caller's instance running
    finally:
        ray.shutdown()
    assert _bytes(tmp_path / "local") == _bytes(tmp_path / "ray")
    assert remote.summary == local.summary


def test_sweep_writes_one_table_and_resumes(tmp_path: Path, cfg9: Table9Config) -> None:
    sweep = SweepConfig(
        experiment="table9",
        base=cfg9.replace(methods=("proposed",)),
        grid={"A12": ["add", "task-only"], "A1": ["multiplicative", "additive"]},
    )
    res = run_experiment(sweep, tmp_path, progress=False)
    assert res.n_run == 4 * 2
    lines = (tmp_path / "sweep.csv").read_text().splitlines()
    assert lines[0] == "option_set,A12,A1,method,n_seeds,total_actions_mean,total_actions_std"
    assert len(lines) == 1 + 4
    assert "A12=task-only,A1=additive" in (tmp_path / "sweep.md").read_text()
    points = res.summary["sweep"]["points"]
    assert points[0]["option_set"] == "A12=add,A1=multiplicative"
    # each point equals running its config on its own
    alone = run_experiment(
        sweep.config_at(points[3]["readings"]), tmp_path / "alone", progress=False
    )
    assert points[3]["table9"] == alone.summary["table9"]
    again = run_experiment(sweep, tmp_path, progress=False)
    assert again.n_skipped == 8 and again.summary == res.summary


def test_sweep_table5(tmp_path: Path, cfg5: Table5Config) -> None:
    sweep = SweepConfig(experiment="table5", base=cfg5, grid={"A15": ["E", "EP"]})
    res = run_experiment(sweep, tmp_path, progress=False)
    header = (tmp_path / "sweep.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["option_set", "A15", "method"] and "large_std" in header
    pts = res.summary["sweep"]["points"]
    assert pts[0]["table5"] != pts[1]["table5"]


def test_load_experiment(tmp_path: Path, cfg9: Table9Config) -> None:
    res = run_experiment(cfg9, tmp_path, progress=False)
    back = load_experiment(tmp_path)
    assert back.config == cfg9 and back.summary == res.summary
    # loading runs nothing: every unit was found finished
    assert (back.n_run, back.n_skipped) == (0, len(res.units))
    np.testing.assert_array_equal(back.table("trials")["actions"], res.table("trials")["actions"])
    (tmp_path / "units" / "table9_previous_seed0_base.npz").unlink()
    with pytest.raises(ConfigError, match="unfinished"):
        load_experiment(tmp_path)
    with pytest.raises(ConfigError, match=r"config\.json"):
        load_experiment(tmp_path / "nothing")


def test_result_accessors(tmp_path: Path, cfg9: Table9Config) -> None:
    res = run_experiment(cfg9, tmp_path, progress=False)
    assert res.experiment == "table9"
    tab = res.table("trials")
    assert tab["method"].shape == (48,) and set(tab["seed"]) == {0, 1}
    assert res.table("inputs") == {}
    with pytest.raises(ConfigError, match="no unit"):
        res.result("proposed", 9)
    assert os.path.samefile(res.files["summary"], tmp_path / "summary.json")
