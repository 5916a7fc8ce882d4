"""Table 9 diagnostics and the switch counterfactuals (sgeval.paper.diagnostics)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from _support.paper_configs import TINY_A, TINY_B, tiny9
from sgeval.agents import QLearningAgent
from sgeval.cli.main import main
from sgeval.envs.layouts import ACTION_DELTAS, GRID_LAYOUT_A, GRID_LAYOUT_B, as_layout
from sgeval.errors import ConfigError
from sgeval.paper import Table9Config, load_experiment, run_experiment
from sgeval.paper.diagnostics import (
    ChangedMove,
    apply_switch_counterfactuals,
    changed_moves,
    snapshot_trials,
)
from sgeval.paper.report import write_report
from sgeval.paper.units import make_units, run_unit


def _pair(a: tuple[str, ...], b: tuple[str, ...]):  # type: ignore[no-untyped-def]
    return as_layout(a, name="a"), as_layout(b, name="b")


def test_changed_moves_of_the_tiny_pair_known_answer() -> None:
    # b walls up (1, 3): reachable from (1, 2) moving right and from (1, 4) moving left;
    # (2, 3) below it is a wall in both.
    a, b = _pair(TINY_A, TINY_B)
    moves = changed_moves(a, b)
    assert [(m.kind, m.target, m.source, m.action) for m in moves] == [
        ("closed", (1, 3), (1, 2), 1),
        ("closed", (1, 3), (1, 4), 3),
    ]
    assert all(m.state == a.index(m.source) for m in moves)


def test_changed_moves_of_the_default_pair_are_exactly_the_moves_into_changed_cells() -> None:
    a, b = _pair(GRID_LAYOUT_A, GRID_LAYOUT_B)
    moves = changed_moves(a, b)
    # Independent enumeration: every (free-in-both source, action) whose step lands on a
    # cell free in one layout and a wall in the other.
    expected = set()
    for r in range(a.height):
        for c in range(a.width):
            if a.is_wall((r, c)) or b.is_wall((r, c)):
                continue
            for k, (dr, dc) in enumerate(ACTION_DELTAS):
                t = (r + dr, c + dc)
                if a.is_wall(t) != b.is_wall(t):
                    expected.add(("closed" if b.is_wall(t) else "opened", t, (r, c), k))
    assert {(m.kind, m.target, m.source, m.action) for m in moves} == expected
    kinds = {m.kind for m in moves}
    assert kinds == {"closed", "opened"}  # the default switch closes one route, opens another
    for m in moves:
        free, walled = (a, b) if m.kind == "closed" else (b, a)
        assert free.step(m.source, m.action) == (m.target, False)
        assert walled.step(m.source, m.action) == (m.source, True)


def test_changed_moves_rejects_layouts_of_different_shapes() -> None:
    a = as_layout(TINY_A, name="a")
    b = as_layout(("#####", "#SsG#", "#####"), name="b")
    with pytest.raises(ConfigError, match="one shape"):
        changed_moves(a, b)


@pytest.mark.parametrize(
    ("trials", "switch", "expected"),
    [
        (800, 400, (400, 401, 450, 800)),
        (100, 50, (50, 51, 100)),
        (420, 400, (400, 401, 420)),
        (10, 10, (10,)),
        (10, 20, (10,)),
    ],
)
def test_snapshot_trials(trials: int, switch: int, expected: tuple[int, ...]) -> None:
    assert snapshot_trials(trials, switch) == expected


def test_apply_switch_counterfactuals_changes_only_what_it_names() -> None:
    agent = QLearningAgent(6, 4, epsilon=0.01, q_init=0.5, seed=0)
    agent.q[:] = np.arange(24, dtype=np.float64).reshape(6, 4)
    before = agent.q.copy()
    moves = [
        ChangedMove("opened", (0, 1), (0, 0), 1, 0),
        ChangedMove("closed", (1, 1), (1, 0), 1, 4),
    ]
    apply_switch_counterfactuals(agent, moves, epsilon_after_switch=None, reset_changed_q=False)
    assert agent.epsilon == 0.01
    np.testing.assert_array_equal(agent.q, before)
    apply_switch_counterfactuals(agent, moves, epsilon_after_switch=0.2, reset_changed_q=True)
    assert agent.epsilon == 0.2
    expected = before.copy()
    expected[0, 1] = expected[4, 1] = 0.5
    np.testing.assert_array_equal(agent.q, expected)


def _trials(cfg: Table9Config, method: str = "proposed", seed: int = 0) -> dict:  # type: ignore[type-arg]
    unit = next(u for u in make_units(cfg) if u.method == method and u.seed == seed)
    return run_unit(unit).tables


def test_a_no_op_counterfactual_leaves_the_unit_unchanged() -> None:
    base = _trials(tiny9())
    same = _trials(tiny9(epsilon_after_switch=0.1))  # tiny9's epsilon is 0.1 already
    for name in ("trials", "q_trace", "snapshots"):
        for col, arr in base[name].items():
            np.testing.assert_array_equal(same[name][col], arr, err_msg=f"{name}.{col}")


@pytest.mark.parametrize(
    "changes", [{"epsilon_after_switch": 1.0}, {"reset_changed_q": True}], ids=["eps", "reset"]
)
def test_counterfactuals_act_at_the_switch_only(changes: dict) -> None:  # type: ignore[type-arg]
    cfg = tiny9(trials=30, switch_after=15, max_steps=40)
    base = _trials(cfg)
    cf = _trials(cfg.replace(**changes))
    k = cfg.switch_after
    for col, arr in base["trials"].items():
        np.testing.assert_array_equal(cf["trials"][col][:k], arr[:k], err_msg=col)
    before = base["q_trace"]["trial"] <= k
    np.testing.assert_array_equal(cf["q_trace"]["q"][before], base["q_trace"]["q"][before])
    assert not np.array_equal(cf["trials"]["actions"][k:], base["trials"]["actions"][k:]) or (
        not np.array_equal(cf["q_trace"]["q"][~before], base["q_trace"]["q"][~before])
    )


def test_snapshots_count_every_visit_once_and_agree_with_the_q_trace() -> None:
    cfg = tiny9(trials=12, switch_after=6)
    tables = _trials(cfg)
    snaps = tables["snapshots"]
    assert sorted(set(snaps["trial"].tolist())) == [6, 7, 12]
    # every trial visits its start cell and one cell per action
    assert snaps["visits"].sum() == (tables["trials"]["actions"] + 1).sum()
    last = snaps["trial"] == 12
    max_q = dict(zip(snaps["state"][last].tolist(), snaps["max_q"][last].tolist(), strict=True))
    qt = tables["q_trace"]
    final = qt["trial"] == 12
    for state, q in zip(qt["state"][final].tolist(), qt["q"][final].tolist(), strict=True):
        assert q <= max_q[state]


def test_config_fields_are_validated_and_round_trip() -> None:
    cfg = Table9Config(epsilon_after_switch=0.1, reset_changed_q=True)
    assert Table9Config.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg
    with pytest.raises(ConfigError, match="epsilon_after_switch"):
        Table9Config(epsilon_after_switch=1.5)
    with pytest.raises(ConfigError, match="reset_changed_q"):
        Table9Config(reset_changed_q="yes")  # type: ignore[arg-type]


def test_report_draws_the_diagnostics(tmp_path: Path) -> None:
    result = run_experiment(tiny9(), tmp_path / "run", jobs=1, progress=False)
    files = write_report(load_experiment(result.out_dir))
    for key in ("q_heatmaps", "q_traces"):
        assert files[key].stat().st_size > 1000
    assert "q_heatmaps.png" in (tmp_path / "run" / "report.md").read_text()


def test_cli_flags_reach_the_config(tmp_path: Path) -> None:
    out = tmp_path / "cf"
    code = main(
        [
            "reproduce",
            "table9",
            "--out",
            str(out),
            "--predictor",
            "last",
            "--seeds",
            "1",
            "--methods",
            "proposed",
            "--trials",
            "4",
            "--switch-after",
            "2",
            "--max-steps",
            "5",
            "--epsilon-after-switch",
            "0.3",
            "--reset-changed-q",
            "--jobs",
            "1",
            "--no-progress",
        ]
    )
    assert code == 0
    config = json.loads((out / "config.json").read_text())["config"]
    assert config["epsilon_after_switch"] == 0.3
    assert config["reset_changed_q"] is True
