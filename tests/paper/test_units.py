"""Units of work: purity, seeding, the records of the two experiments."""

from __future__ import annotations

import numpy as np
import pytest

from _support.paper_configs import TINY_A, tiny5, tiny9
from sgeval.agents import QLearningAgent
from sgeval.envs.layouts import parse_layout
from sgeval.errors import ConfigError
from sgeval.paper import (
    SweepConfig,
    Table5Config,
    Table9Config,
    Unit,
    greedy_route,
    make_evaluator,
    make_predictor_for,
    make_units,
    run_unit,
    unit_seeds,
)
from sgeval.predictors import LastValuePredictor


def _same(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_units_order_and_ids(cfg9: Table9Config) -> None:
    units = make_units(cfg9)
    assert [(u.method, u.seed) for u in units] == [
        (m, s) for m in ("previous", "prototype", "proposed") for s in (0, 1)
    ]
    assert len({u.unit_id for u in units}) == len(units)
    assert units[0].unit_id == "table9_previous_seed0_base"
    sweep = SweepConfig(experiment="table9", base=cfg9, grid={"A7": ["ar-1", "ar-3"]})
    su = make_units(sweep)
    assert len(su) == 2 * len(units)
    assert su[-1].unit_id == "table9_proposed_seed1_A7-ar-3"
    assert su[-1].config.window == 3 and su[-1].option_label == "A7=ar-3"
    with pytest.raises(ConfigError, match="config"):
        make_units("table9")  # type: ignore[arg-type]


def test_unit_seeds_are_method_independent_and_distinct() -> None:
    env0, agent0 = unit_seeds(0)
    assert unit_seeds(0) == (env0, agent0)
    assert env0 != agent0
    assert unit_seeds(1) != (env0, agent0)
    root = np.random.SeedSequence(0).spawn(2)
    assert env0 == int(root[0].generate_state(1)[0])


def test_run_unit_is_pure(cfg9: Table9Config) -> None:
    unit = make_units(cfg9)[4]
    a, b = run_unit(unit), run_unit(unit)
    _same(a.tables["trials"], b.tables["trials"])
    assert a.meta["routes"] == b.meta["routes"]
    other = run_unit(Unit(cfg9, unit.method, unit.seed + 7))
    assert not np.array_equal(a.tables["trials"]["return"], other.tables["trials"]["return"])
    with pytest.raises(ConfigError, match="unit"):
        run_unit("x")  # type: ignore[arg-type]


def test_table9_records(cfg9: Table9Config) -> None:
    res = run_unit(make_units(cfg9)[5])
    tr = res.tables["trials"]
    assert list(tr["trial"]) == list(range(1, 9))
    assert list(tr["layout"]) == [0, 0, 0, 0, 1, 1, 1, 1]
    assert np.all((tr["actions"] >= 1) & (tr["actions"] <= cfg9.max_steps))
    # a trial shorter than the limit ended at the goal
    assert np.all(tr["reached_goal"][tr["actions"] < cfg9.max_steps])
    assert np.all(np.abs(tr["mean_R"]) <= 1.0)
    # return = task return + weight * sum R
    np.testing.assert_allclose(tr["return"], tr["task_return"] + tr["mean_R"] * tr["actions"])
    routes = res.meta["routes"]
    assert routes["switch"]["trial"] == 4 and routes["switch"]["layout_index"] == 0
    assert routes["end"]["trial"] == 8 and routes["end"]["layout_index"] == 1
    assert routes["end"]["cells"][0] == [1, 1]  # the start of both tiny layouts
    assert "actions" not in res.tables


def test_table9_no_switch_within_trials() -> None:
    res = run_unit(make_units(tiny9(trials=3, switch_after=4))[0])
    assert res.meta["routes"]["switch"] is None
    assert res.meta["routes"]["end"]["layout_index"] == 0


def test_table9_record_actions(cfg9: Table9Config) -> None:
    res = run_unit(make_units(cfg9.replace(record_actions=True))[0])
    act = res.tables["actions"]
    assert act["trial"].shape[0] == res.tables["trials"]["actions"].sum()
    assert set(np.unique(act["action"])) <= {0, 1, 2, 3}
    np.testing.assert_allclose(
        np.bincount(act["trial"] - 1, weights=act["R"]),
        res.tables["trials"]["mean_R"] * res.tables["trials"]["actions"],
    )


def test_sge_weight_zero_makes_methods_identical(cfg9: Table9Config) -> None:
    """With r = r_task only, every method learns the same: the agent stream is shared."""
    cfg = cfg9.replace(sge_weight=0.0)
    res = {u.method: run_unit(u) for u in make_units(cfg) if u.seed == 0}
    ref = res["previous"].tables["trials"]["actions"]
    for m in ("prototype", "proposed"):
        np.testing.assert_array_equal(res[m].tables["trials"]["actions"], ref)
        np.testing.assert_array_equal(
            res[m].tables["trials"]["task_return"], res["previous"].tables["trials"]["task_return"]
        )
    # ... and the SGE reward does change the learning when it is on
    on = {u.method: run_unit(u) for u in make_units(cfg9) if u.seed == 0}
    assert not all(
        np.array_equal(on[m].tables["trials"]["return"], on["previous"].tables["trials"]["return"])
        for m in ("prototype", "proposed")
    )


def test_table9_config_fields_change_the_run(cfg9: Table9Config) -> None:
    base = run_unit(make_units(cfg9)[0]).tables["trials"]
    for change in (
        {"alpha": 0.9},
        {"epsilon": 0.5},
        {"sge_weight": 3.0},
        {"max_steps": 10},
        {"q_init": 5.0},
        {"signal": "per_action"},
        {"amplitudes": {"m": 0.1}},
        {"readings": {"A5": "signed"}},
        {"predictor": "mean"},
        {"gamma": 0.1},
    ):
        other = run_unit(make_units(cfg9.replace(**change))[0]).tables["trials"]
        assert not np.array_equal(other["return"], base["return"]), change


def test_table5_records_and_shared_stream(cfg5: Table5Config) -> None:
    res = {u.method: run_unit(u) for u in make_units(cfg5)}
    inp = res["proposed"].tables["inputs"]
    n_actions = 10  # "SsssmmmlllG": 10 moves right
    assert inp["psi"].shape == (n_actions * 100,)
    assert list(res["proposed"].tables["actions"]["vibration"]) == list("sssmmmllls")
    assert list(np.unique(inp["input"])) == list(range(100))
    assert inp["action"][0] == 1 and inp["action"][-1] == n_actions
    # the same inputs (and predictor, so the same D) for every method
    for m in ("previous", "prototype"):
        np.testing.assert_array_equal(res[m].tables["inputs"]["psi"], inp["psi"])
        np.testing.assert_array_equal(res[m].tables["inputs"]["D"], inp["D"])
    assert np.all(np.isnan(res["previous"].tables["inputs"]["EC"]))
    assert np.all(np.isnan(res["prototype"].tables["inputs"]["dG"]))
    assert np.all(np.isfinite(inp["dG"]))
    # amplitudes: |psi| <= A of the zone
    amp = {"s": 0.5, "m": 2.5, "l": 9.5}
    bound = np.vectorize(amp.get)(inp["vibration"])
    assert np.all(np.abs(inp["psi"]) <= bound)
    tr = res["proposed"].tables["trials"]
    assert tr["actions"][0] == n_actions and bool(tr["reached_goal"][0])
    assert tr["mean_E"][0] == pytest.approx(inp["E"].mean())


def test_table5_matches_a_hand_loop(cfg5: Table5Config) -> None:
    """The unit's records equal driving the env and a fresh evaluator by hand."""
    from sgeval.envs.corridor import VibrationCorridor

    unit = make_units(cfg5)[2]
    rec = run_unit(unit).tables["inputs"]
    env = VibrationCorridor(cfg5.layout)
    ev = make_evaluator(cfg5, unit.method)
    env.reset(seed=unit_seeds(unit.seed)[0])
    Es = []
    done = False
    while not done:
        _, _, term, trunc, info = env.step(0)
        Es.append(ev.evaluate_action(info["sensor"])[1].E)
        done = term or trunc
    np.testing.assert_array_equal(np.concatenate(Es), rec["E"])


def test_greedy_route_known_answer() -> None:
    lay = parse_layout(list(TINY_A), name="tiny")
    agent = QLearningAgent(lay.n_cells, 4, seed=0)
    for c in range(1, 5):  # along the top row: right
        agent.q[lay.index((1, c)), 1] = 1.0
    cells, reached = greedy_route(agent, lay, 10)
    assert reached and cells == [(1, c) for c in range(1, 6)]
    agent.q[lay.index((1, 3)), 1] = -1.0  # now up (a wall) at column 3: stuck there
    cells, reached = greedy_route(agent, lay, 6)
    assert not reached and len(cells) == 7 and cells[-1] == (1, 3)


def test_predictor_builder() -> None:
    assert isinstance(make_predictor_for(tiny5()), LastValuePredictor)
    svr = make_predictor_for(Table5Config(window=3, min_samples=2, engine="fast"))
    assert (svr.window, svr.min_samples, svr.engine) == (3, 2, "fast")


def test_table5_config_fields_change_the_evaluations(cfg5: Table5Config) -> None:
    def E(cfg: Table5Config) -> np.ndarray:
        return run_unit(make_units(cfg)[2]).tables["inputs"]["E"]

    base = E(cfg5)
    for change in (
        {"signal": "per_action"},
        {"amplitudes": {"l": 5.0}},
        {"readings": {"A6": "multiply"}},
        {"predictor": "mean"},
        {"seed": 4},
        {"layout": "SssmmllllG"},
    ):
        other = E(cfg5.replace(**change))
        assert other.shape != base.shape or not np.array_equal(other, base), change
    assert E(cfg5.replace(n_inputs=10)).shape == (10 * 10,)
    assert run_unit(make_units(cfg5.replace(methods=("previous",)))[0]).method == "previous"
