"""Flags generated from the configs: one per field, parse -> config, aliases, --jobs auto."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import inspect
import io
import json
import shlex
from pathlib import Path
from typing import Any

import pytest

from sgeval._config import field_doc, field_flag, plain_doc
from sgeval.agents import QLearningConfig
from sgeval.benchmark import NoisyTVConfig, VibrationGridBenchConfig
from sgeval.benchmark.minigrid import MiniGridBenchConfig
from sgeval.cli import build_parser, main
from sgeval.cli.bench import bench_config_from_args, minigrid_config_from_args
from sgeval.cli.main import experiment_config_from_args, sweep_config_from_args
from sgeval.cli.options import (
    MIN_UNITS_PER_WORKER,
    add_config_options,
    auto_jobs,
    cli_fields,
    config_changes,
    resolve_jobs,
)
from sgeval.paper import SweepConfig, Table5Config, Table9Config, with_readings


def _parse(line: str) -> argparse.Namespace:
    return build_parser().parse_args(shlex.split(line))


def _help(path: list[str]) -> str:
    """The ``--help`` text of a subcommand, with its lines joined."""
    out = io.StringIO()
    with pytest.raises(SystemExit), contextlib.redirect_stdout(out):
        build_parser().parse_args([*path, "--help"])
    return " ".join(out.getvalue().split())


# -- every field has a flag ------------------------------------------------------------------
COMMANDS: list[tuple[list[str], type[Any]]] = [
    (["reproduce", "table5"], Table5Config),
    (["reproduce", "table9"], Table9Config),
    (["reproduce", "quick"], Table5Config),
    (["reproduce", "quick"], Table9Config),
    (["sweep"], SweepConfig),
    (["sweep"], Table5Config),
    (["sweep"], Table9Config),
    (["bench", "noisy-tv"], NoisyTVConfig),
    (["bench", "vibration-grid"], VibrationGridBenchConfig),
    (["bench", "minigrid"], MiniGridBenchConfig),
]
#: Fields the command line sets another way (their documentation says how).
NOT_FLAGS = {
    ("ExperimentConfig", "readings"),  # --reading ID=NAME
    ("Table9Config", "layouts"),  # --layout NAME
    ("SweepConfig", "base"),  # the experiment's own flags
}


@pytest.mark.parametrize(("path", "cls"), COMMANDS, ids=lambda x: getattr(x, "__name__", None))
def test_every_config_field_has_a_documented_flag(path: list[str], cls: type[Any]) -> None:
    text = _help(path)
    flagged = {f.name for f in cli_fields(cls)}
    for f in dataclasses.fields(cls):
        if f.name not in flagged:
            owner = next(k.__name__ for k in cls.__mro__ if f.name in inspect.get_annotations(k))
            assert (owner, f.name) in NOT_FLAGS, f"{cls.__name__}.{f.name} has no flag"
            continue
        flag = "--" + field_flag(f)
        assert f" {flag} " in text or f" {flag}," in text, f"{path}: {cls.__name__} lacks {flag}"
    first_words = " ".join(plain_doc(field_doc(dataclasses.fields(cls)[-1])).split()[:4])
    assert first_words in text  # the help is the field's documentation


def test_the_help_comes_from_the_field_documentation() -> None:
    text = _help(["reproduce", "table9"])
    assert "Q-learning rate, in (0, 1] (Table 7: 0.3)" in text
    assert "--seed0" not in text and "--sge-weight" not in text and "--layout-seed" not in text


def test_generated_flags_check_values_and_name_the_option(
    capsys: pytest.CaptureFixture[str],
) -> None:
    for line, message in [
        ("reproduce table9 --out x --alpha 0", "argument --alpha: alpha must lie in (0.0, 1.0]"),
        ("reproduce table9 --out x --svr-gamma auto", "argument --svr-gamma:"),
        ("reproduce table9 --out x --layout nope", "argument --layout: layout must be one of"),
        ("reproduce table5 --out x --corridor GssS", "argument --corridor:"),
        ("bench noisy-tv --out x --weight-override none=1", "weight_overrides key"),
        ("bench minigrid --out x --arms sge", "argument --arms: invalid choice"),
    ]:
        with pytest.raises(SystemExit) as exc:
            _parse(line)
        assert exc.value.code == 2
        assert message in capsys.readouterr().err, line


def test_helper_adds_a_flag_per_field_with_none_defaults() -> None:
    parser = argparse.ArgumentParser()
    flags = add_config_options(parser, QLearningConfig)
    assert flags == ["alpha", "gamma", "epsilon", "q-init"]
    args = parser.parse_args([])
    assert config_changes(QLearningConfig, args) == {}  # None: the config's default
    args = parser.parse_args(["--q-init", "-1", "--gamma", "1"])
    assert QLearningConfig(**config_changes(QLearningConfig, args)) == QLearningConfig(
        q_init=-1.0, gamma=1.0
    )


# -- parse -> config, one test per generated command ------------------------------------------
def test_reproduce_table5_parses_to_its_config() -> None:
    args = _parse(
        "reproduce table5 --out x --seed 3 --seeds 2 --corridor SsmlG --average EP "
        "--methods proposed previous --predictor last --amplitudes s=1 l=8 --reading A1=additive"
    )
    expected = Table5Config(
        seed=3,
        seeds=2,
        layout="SsmlG",
        average="EP",
        methods=("proposed", "previous"),
        predictor="last",
        amplitudes={"s": 1.0, "l": 8.0},
    )
    assert experiment_config_from_args("table5", args) == with_readings(
        expected, {"A1": "additive"}
    )


def test_reproduce_table9_parses_to_its_config() -> None:
    args = _parse(
        "reproduce table9 --out x --quick --trials 7 --weight 0.5 --record-actions "
        "--epsilon-after-switch 0.2 --layout 3 --alpha 0.5 --svr-gamma 0.5 --seed 4 "
        "--n-inputs 20 --reading literal A7=ar-3"
    )
    expected = Table9Config.quick(
        trials=7,
        sge_weight=0.5,
        record_actions=True,
        epsilon_after_switch=0.2,
        layout="seed-3",
        alpha=0.5,
        svr_gamma=0.5,
        seed0=4,
        n_inputs=20,
        window=3,
    )
    assert experiment_config_from_args("table9", args) == expected


def test_hidden_aliases_reach_the_same_field() -> None:
    new = _parse("reproduce table9 --out x --seed 2 --weight 0.25 --layout 5")
    old = _parse("reproduce table9 --out x --seed0 2 --sge-weight 0.25 --layout-seed 5")
    assert experiment_config_from_args("table9", new) == experiment_config_from_args("table9", old)
    old_bench = _parse("bench noisy-tv --out x --seed0 3")
    assert bench_config_from_args(old_bench) == NoisyTVConfig(seed0=3)


def test_reproduce_quick_parses_to_both_quick_configs() -> None:
    args = _parse("reproduce quick --out x --seed 2 --seeds 1 --trials 6 --average EP --no-switch")
    assert experiment_config_from_args("table5", args) == Table5Config.quick(
        seed=2, seeds=1, average="EP"
    )
    assert experiment_config_from_args("table9", args) == Table9Config.quick(
        seed0=2, seeds=1, trials=6, switch_after=6
    )
    with pytest.raises(SystemExit):
        _parse("reproduce quick --out x --quick")  # the target is already the quick variant


def test_sweep_parses_to_its_config() -> None:
    args = _parse(
        "sweep --out x --experiment table9 --quick --grid A7=ar-1,time --grid A1=additive "
        "--methods proposed --trials 6 --switch-after 3"
    )
    expected = SweepConfig(
        experiment="table9",
        base=Table9Config.quick(methods=("proposed",), trials=6, switch_after=3),
        grid={"A7": ["ar-1", "time"], "A1": ["additive"]},
    )
    assert sweep_config_from_args(args) == expected


def test_bench_noisy_tv_parses_to_its_config() -> None:
    args = _parse(
        "bench noisy-tv --out x --seed 3 --seeds 4 --episodes 9 --weight-override icm=0.5 "
        "--weight-override rnd=2 --no-normalize-prediction-error --alpha 0.5 --methods none icm"
    )
    assert bench_config_from_args(args) == NoisyTVConfig(
        seed0=3,
        seeds=4,
        episodes=9,
        weight_overrides={"icm": 0.5, "rnd": 2.0},
        normalize_prediction_error=False,
        alpha=0.5,
        methods=("none", "icm"),
    )


def test_bench_vibration_grid_parses_to_its_config() -> None:
    args = _parse(
        "bench vibration-grid --out x --quick --trials 20 --switch-after 10 --engine fast "
        "--update-every 4 --q-init 1"
    )
    assert bench_config_from_args(args) == VibrationGridBenchConfig.quick(
        trials=20, switch_after=10, engine="fast", update_every=4, q_init=1.0
    )


def test_bench_minigrid_parses_to_its_config() -> None:
    args = _parse(
        "bench minigrid --out x --smoke --seed 2 --arms none count --envs doorkey --weight 0.2 "
        "--frames 512 --sge-noise 0"
    )
    assert minigrid_config_from_args(args) == MiniGridBenchConfig.smoke(
        seed0=2, arms=("none", "count"), envs=("doorkey",), weight=0.2, frames=512, sge_noise=0.0
    )
    assert minigrid_config_from_args(_parse("bench minigrid --out x")) == MiniGridBenchConfig()


# -- --jobs auto -------------------------------------------------------------------------------
def test_auto_jobs_rule() -> None:
    assert MIN_UNITS_PER_WORKER == 2
    assert auto_jobs(3, cores=16) == 1  # Table 5: fewer units than pay back two workers
    assert auto_jobs(0, cores=4) == auto_jobs(1, cores=4) == 1
    assert auto_jobs(4, cores=16) == 2
    assert auto_jobs(6, cores=2) == 2  # the quick Table 9 on two cores
    assert auto_jobs(15, cores=16) == 7 and auto_jobs(15, cores=4) == 4
    assert resolve_jobs(None, 3) == 1 and resolve_jobs(5, 3) == 5


@pytest.mark.parametrize(
    "line",
    ["reproduce table9 --out x", "sweep --out x --experiment table5", "bench minigrid --out x"],
)
def test_jobs_defaults_to_auto_everywhere(line: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert _parse(line).jobs is None  # auto
    assert _parse(line + " --jobs auto").jobs is None
    assert _parse(line + " --jobs 3").jobs == 3
    with pytest.raises(SystemExit):
        _parse(line + " --jobs 0")
    assert "--jobs" in capsys.readouterr().err


# -- sgeval report on benchmark folders -----------------------------------------------------------
def test_report_redraws_a_benchmark_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["bench", "vibration-grid", "--out", str(tmp_path)]
    argv += shlex.split("--seeds 2 --trials 2 --switch-after 1 --max-steps 5 --methods none")
    assert main([*argv, "--no-progress"]) == 0
    (tmp_path / "report.md").unlink()
    capsys.readouterr()
    assert main(["report", str(tmp_path)]) == 0
    assert (tmp_path / "report.md").exists() and "report.md" in capsys.readouterr().out


def test_report_of_an_unfinished_minigrid_folder_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    header = {"experiment": "minigrid", "config": MiniGridBenchConfig().to_dict()}
    (tmp_path / "config.json").write_text(json.dumps(header))
    assert main(["report", str(tmp_path)]) == 2  # no unit yet: one line, no traceback
    assert "unfinished" in capsys.readouterr().err
    # a summary.json alone is not trusted: the report reads and checks the unit files
    cell = {"mean": 0.5, "ci95": [0.1, 0.9], "per_seed": [0.4, 0.6]}
    summary = {"minigrid": {"doorkey": {"none": {"success_rate": cell}}}, "built_from": []}
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    assert main(["report", str(tmp_path)]) == 2
    assert "unfinished" in capsys.readouterr().err
