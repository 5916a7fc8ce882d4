"""Experiment configs: defaults, validation, round trips, readings, sweeps."""

from __future__ import annotations

import json
import pickle
from typing import Any

import pytest

from _support.paper_configs import TINY_A, TINY_B, tiny5, tiny9
from sgeval.errors import ConfigError
from sgeval.paper import (
    OPTION_REGISTER,
    READINGS,
    SweepConfig,
    Table5Config,
    Table9Config,
    check_readings,
    config_from_dict,
    describe_register,
    make_constants,
    resolve_preset,
    with_readings,
)


def test_table9_defaults_are_the_papers() -> None:
    c = Table9Config()
    assert (c.alpha, c.gamma, c.epsilon) == (0.3, 0.9, 0.01)  # Table 7
    assert (c.trials, c.switch_after, c.max_steps, c.seeds) == (800, 400, 100, 5)  # Table 6
    assert c.seed_list == (0, 1, 2, 3, 4)
    assert c.methods == ("previous", "prototype", "proposed")
    assert (c.predictor, c.engine, c.n_inputs, c.sge_weight, c.signal) == (
        "svr",
        "exact",
        100,
        1.0,
        "iid",
    )
    assert c.ceiling == 80_000


def test_table5_defaults() -> None:
    c = Table5Config()
    assert c.seed_list == (0,)
    assert (c.average, c.layout, c.predictor, c.engine) == ("E", None, "svr", "exact")
    assert Table5Config(seed=3, seeds=2).seed_list == (3, 4)


def test_quick_variants() -> None:
    q = Table9Config.quick()
    assert (q.seeds, q.trials, q.switch_after) == (2, 100, 50)
    assert Table9Config.quick(trials=50).trials == 50
    assert Table5Config.quick() == Table5Config()
    s = SweepConfig.quick("table5")
    assert s.base == Table5Config.quick()


@pytest.mark.parametrize("cfg", [tiny5(), tiny9(), Table9Config(readings={"A1": "additive"})])
def test_json_round_trip(cfg: Any) -> None:
    data = json.loads(json.dumps(cfg.to_dict()))
    back = type(cfg).from_dict(data)
    assert back == cfg
    assert back.to_dict() == cfg.to_dict()
    assert config_from_dict(cfg.experiment, data) == cfg


def test_configs_are_hashable_picklable_and_read_only() -> None:
    c = tiny9(amplitudes={"s": 1.0}, readings={"A3": "exponential"})
    assert pickle.loads(pickle.dumps(c)) == c
    assert hash(pickle.loads(pickle.dumps(c))) == hash(c)
    with pytest.raises(AttributeError):
        c.trials = 3  # type: ignore[misc]
    with pytest.raises(TypeError):
        c.readings["A1"] = "additive"  # type: ignore[index]


def test_replace_validates_and_names_unknown_fields() -> None:
    c = tiny9()
    assert c.replace(trials=3).trials == 3
    with pytest.raises(ConfigError, match="no_such"):
        c.replace(no_such=1)
    with pytest.raises(ConfigError, match="trials"):
        c.replace(trials=0)
    with pytest.raises(ConfigError, match="bogus"):
        Table9Config.from_dict({"bogus": 1})
    with pytest.raises(ConfigError, match="mapping"):
        Table9Config.from_dict([1, 2])


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("methods", ()),
        ("methods", ("previous", "previous")),
        ("methods", ("nope",)),
        ("methods", "proposed"),
        ("n_inputs", 0),
        ("signal", "gauss"),
        ("amplitudes", {"x": 1.0}),
        ("amplitudes", {"s": -1.0}),
        ("amplitudes", [1.0]),
        ("predictor", "oracle"),
        ("engine", "gpu"),
        ("features", "lags"),
        ("window", 0),
        ("svr_C", 0.0),
        ("svr_epsilon", -0.1),
        ("svr_gamma", "auto"),
        ("svr_gamma", -1.0),
        ("svr_tol", 0.0),
        ("max_samples", 0),
        ("min_samples", 0),
        ("readings", {"A99": "x"}),
        ("readings", {"A1": "nope"}),
        ("readings", {"A7": "ar-3"}),
        ("seed0", -1),
        ("seeds", 0),
        ("trials", 0),
        ("switch_after", 0),
        ("max_steps", 0),
        ("alpha", 0.0),
        ("gamma", 1.5),
        ("epsilon", -0.1),
        ("q_init", float("nan")),
        ("sge_weight", float("inf")),
        ("record_actions", 1),
        ("layouts", ()),
        ("layouts", "#S G#"),
        ("layouts", (TINY_A, ("#####", "#SG##"))),
    ],
)
def test_table9_validation_names_the_field(field: str, value: Any) -> None:
    with pytest.raises(ConfigError) as err:
        tiny9(**{field: value})
    key = {"amplitudes": "amplitudes", "readings": "readings", "layouts": "layouts"}.get(
        field, field
    )
    assert key in str(err.value)


@pytest.mark.parametrize(
    ("field", "value"),
    [("seed", -1), ("seeds", 0), ("average", "ES"), ("layout", 5), ("layout", "GssS")],
)
def test_table5_validation_names_the_field(field: str, value: Any) -> None:
    with pytest.raises(ConfigError) as err:
        tiny5(**{field: value})
    assert field in str(err.value) or "layout" in str(err.value)


def test_min_samples_must_not_exceed_max_samples() -> None:
    with pytest.raises(ConfigError, match="min_samples"):
        tiny9(min_samples=20, max_samples=10)


# -- readings ------------------------------------------------------------------------------
def test_with_readings_applies_both_kinds() -> None:
    c = with_readings(Table9Config(), {"A7": "ar-3", "A1": "additive", "A12": "weight-0.5"})
    assert (c.features, c.window, c.sge_weight) == ("ar", 3, 0.5)
    assert dict(c.readings) == {"A1": "additive"}
    assert make_constants(c, "proposed").fear_form == "additive"
    assert make_constants(c, "previous") == make_constants(Table9Config(), "previous")
    c5 = with_readings(Table5Config(), {"A15": "EP", "A12": "task-only", "A14": "per-action"})
    assert (c5.average, c5.signal) == ("EP", "per_action")  # A12 does not concern Table 5
    assert with_readings(Table9Config(), {"A15": "EP"}) == Table9Config()


def test_every_option_reading_gives_a_valid_config() -> None:
    for rid, entry in OPTION_REGISTER.items():
        for name in entry.readings:
            for cls in (Table5Config, Table9Config):
                with_readings(cls(), {rid: name})  # must not raise
        assert entry.default in entry.readings, rid


def test_default_readings_equal_the_defaults() -> None:
    defaults = {rid: e.default for rid, e in OPTION_REGISTER.items()}
    assert with_readings(Table9Config(), defaults) == Table9Config()
    assert with_readings(Table5Config(), defaults) == Table5Config()


def test_reading_errors_name_the_field() -> None:
    with pytest.raises(ConfigError, match="A7"):
        with_readings(Table9Config(), {"A7": "nope"})
    with pytest.raises(ConfigError, match="A42"):
        check_readings("readings", {"A42": "x"})
    with pytest.raises(ConfigError, match="reading"):
        resolve_preset("nope")
    assert resolve_preset("literal") == {}
    assert "literal" in READINGS
    text = describe_register()
    assert "A1 " in text and "A15" in text and "literal" in text


# -- sweeps --------------------------------------------------------------------------------
def test_sweep_points_and_round_trip() -> None:
    s = SweepConfig(
        experiment="table9", base=tiny9(), grid={"A7": ["ar-1", "time"], "A1": ["additive"]}
    )
    assert s.points() == [{"A7": "ar-1", "A1": "additive"}, {"A7": "time", "A1": "additive"}]
    assert s.config_at(s.points()[1]).features == "time"
    back = SweepConfig.from_dict(json.loads(json.dumps(s.to_dict())))
    assert back == s
    assert SweepConfig(experiment="table5").base == Table5Config()
    assert SweepConfig(experiment="table5", base=tiny5()).points() == [{}]


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"experiment": "table7"}, "experiment"),
        ({"experiment": "table5", "base": Table9Config()}, "base"),
        ({"grid": {"A7": []}}, "grid"),
        ({"grid": {"A7": ["ar-1", "ar-1"]}}, "grid"),
        ({"grid": {"A7": ["nope"]}}, "A7"),
        ({"grid": {"A99": ["x"]}}, "A99"),
        ({"grid": (("A7", ("ar-1",)), ("A7", ("time",)))}, "twice"),
        ({"grid": {"A15": ["EP"]}}, "A15"),
        ({"grid": "A7"}, "grid"),
    ],
)
def test_sweep_validation(kwargs: dict[str, Any], field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        SweepConfig(**kwargs)


def test_layouts_accept_lists() -> None:
    c = tiny9(layouts=[list(TINY_A), list(TINY_B)])
    assert c.layouts == (TINY_A, TINY_B)


# -- the config base (sgeval._config) --------------------------------------------------------
from sgeval._config import (  # noqa: E402
    Boolean,
    ConfigBase,
    Interval,
    MappingOf,
    Options,
    Satisfies,
    TupleOf,
    check_constraints,
    field_doc,
)


@pytest.mark.parametrize(
    ("rule", "good", "normalised"),
    [
        (Interval(int, 1, None), 3, 3),
        (Interval(int, 0, 10, closed="neither"), 9, 9),
        (Interval(float, 0, 1, closed="right"), 1, 1.0),
        (Interval(float, 0, None), 0, 0.0),
        (Interval(float, None, None), -1e300, -1e300),
        (Interval(float, 2, None, closed="neither"), 2.5, 2.5),
        (Options(("a", "b")), "b", "b"),
        (Boolean(), False, False),
        (TupleOf(("x", "y", "z")), ["z", "x"], ("z", "x")),
        (MappingOf(("s", "m"), Interval(float, 0, None)), {"m": 1, "s": 2}, {"m": 1.0, "s": 2.0}),
    ],
)
def test_constraints_accept_known_values(rule: Any, good: Any, normalised: Any) -> None:
    from sgeval._config import FrozenMap

    out = rule.check("field", good)
    assert out == normalised
    expected = FrozenMap if isinstance(normalised, dict) else type(normalised)
    assert type(out) is expected  # floats as float, sequences as tuples, mappings frozen


@pytest.mark.parametrize(
    ("rule", "bad", "text"),
    [
        (Interval(int, 1, None), 0, "field must be >= 1, got 0"),
        (Interval(int, 1, None), 1.0, "field must be an integer, got 1.0"),
        (Interval(int, 1, None), True, "field must be an integer, got True"),
        (Interval(int, 0, 10, closed="neither"), 10, "field must be <= 9, got 10"),
        (Interval(float, 0, 1, closed="right"), 0.0, "field must lie in (0.0, 1.0], got 0.0"),
        (Interval(float, 0, 1), 1.5, "field must lie in [0.0, 1.0], got 1.5"),
        (Interval(float, 0, None), -0.1, "field must be >= 0, got -0.1"),
        (Interval(float, 0, None, closed="neither"), 0, "field must be > 0, got 0"),
        (Interval(float, 2, None, closed="neither"), 2, "field must be > 2, got 2"),
        (Interval(float, None, 5), 6.0, "field must be <= 5, got 6.0"),
        (Interval(float, None, None), float("nan"), "field must be finite, got nan"),
        (Interval(float, None, None), "1", "field must be a real number, got '1'"),
        (Options(("a", "b")), "c", "field must be one of ('a', 'b'), got 'c'"),
        (Options(("a", "b")), 1, "field must be one of ('a', 'b'), got 1"),
        (Boolean(), 1, "field must be a bool, got 1"),
        (TupleOf(("x", "y")), "x", "field must be a sequence of names from ('x', 'y'), got 'x'"),
        (TupleOf(("x", "y")), (), "field must name at least one of ('x', 'y')"),
        (TupleOf(("x", "y")), ("x", "w"), "field must be one of ('x', 'y'), got 'w'"),
        (TupleOf(("x", "y")), ("x", "x"), "field must not repeat a name, got ('x', 'x')"),
        (MappingOf(("s",), Interval(float, 0, None)), [1], "field must be a mapping"),
        (MappingOf(("s",), Interval(float, 0, None)), {"q": 1.0}, "field key must be one of"),
        (MappingOf(("s",), Interval(float, 0, None)), {"s": -1}, "field['s'] must be >= 0"),
    ],
)
def test_constraints_refuse_naming_the_field_and_value(rule: Any, bad: Any, text: str) -> None:
    with pytest.raises(ConfigError) as err:
        rule.check("field", bad)
    assert str(err.value).startswith(text)


def test_check_constraints_picks_the_message_of_the_rule_that_claims_the_value() -> None:
    gamma = [Options(("scale",)), Interval(float, 0, None, closed="neither")]
    assert check_constraints("svr_gamma", "scale", gamma) == "scale"
    assert check_constraints("svr_gamma", 2, gamma) == 2.0
    with pytest.raises(ConfigError, match=r"svr_gamma must be > 0, got -1"):
        check_constraints("svr_gamma", -1, gamma)  # a number: the interval's message
    with pytest.raises(ConfigError, match=r"svr_gamma must be one of \('scale',\), got 'x'"):
        check_constraints("svr_gamma", "x", gamma)  # a string: the options' message
    optional = [Interval(float, 0, 1), None]
    assert check_constraints("eps", None, optional) is None
    with pytest.raises(ConfigError, match=r"eps must be a real number in \[0, 1\] or None, got"):
        check_constraints("eps", [0.5], optional)
    odd = Satisfies(lambda n, v: v if v % 2 else (_ for _ in ()).throw(ConfigError(n)), "odd")
    assert check_constraints("n", 3, [odd]) == 3


def _config_classes() -> list[type[ConfigBase]]:
    from sgeval.agents import QLearningConfig
    from sgeval.benchmark import NoisyTVConfig, VibrationGridBenchConfig
    from sgeval.benchmark.minigrid import MiniGridBenchConfig

    return [
        QLearningConfig,
        Table5Config,
        Table9Config,
        SweepConfig,
        NoisyTVConfig,
        VibrationGridBenchConfig,
        MiniGridBenchConfig,
    ]


@pytest.mark.parametrize("cls", _config_classes(), ids=lambda c: c.__name__)
def test_every_field_has_a_doc_and_a_constraint(cls: type[ConfigBase]) -> None:
    import dataclasses

    constraints = cls.parameter_constraints()
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        assert len(field_doc(f)) > 10, f"{cls.__name__}.{f.name} has no documentation"
        assert f.name in constraints, f"{cls.__name__}.{f.name} has no constraint"
    assert set(constraints) == {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    assert cls.field_docs()[dataclasses.fields(cls)[0].name]  # type: ignore[arg-type]


@pytest.mark.parametrize("cls", _config_classes(), ids=lambda c: c.__name__)
def test_every_config_round_trips_and_refuses_unknown_keys(cls: type[ConfigBase]) -> None:
    cfg = cls()
    data = json.loads(json.dumps(cfg.to_dict()))
    assert cls.from_dict(data) == cfg and cls.from_dict(data).to_dict() == data
    with pytest.raises(ConfigError, match=r"no field\(s\) \['nope'\]"):
        cls.from_dict({**data, "nope": 1})
    with pytest.raises(ConfigError, match="nope"):
        cfg.replace(nope=1)  # type: ignore[attr-defined]


def test_a_run_folders_config_dict_is_unchanged() -> None:
    """The dict of a config written before the config base (a family-study folder)
    rebuilds to the same dict and hash, so the folder still resumes."""
    from pathlib import Path

    from sgeval.runs.store import config_hash

    root = Path(__file__).resolve().parents[2]
    path = root / "studies/table9_family/family/A14-per-action/default/config.json"
    if not path.exists():
        pytest.skip("the family study's folder is not in this checkout")
    header = json.loads(path.read_text())
    cfg = config_from_dict(header["experiment"], header["config"])
    assert cfg.to_dict() == header["config"]
    rebuilt = {"experiment": header["experiment"], "config": cfg.to_dict()}
    assert config_hash(rebuilt) == config_hash(header)
