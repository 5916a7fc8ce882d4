"""The IntrinsicReward contract, checked for every module."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from _support.rewards import FACTORIES, batch_stream, random_batch, run
from sgeval.errors import ConfigError, InputError, LifecycleError
from sgeval.rewards import IntrinsicReward, TransitionBatch
from sgeval.rewards.moments import RunningMoments, update_moments

NAMES = sorted(FACTORIES)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("method", ["compute", "update", "state_dict"])
def test_use_before_reset_raises(name: str, method: str) -> None:
    module = FACTORIES[name]()
    batch = random_batch(np.random.default_rng(0))
    with pytest.raises(LifecycleError, match=r"before reset"):
        if method == "state_dict":
            module.state_dict()
        else:
            getattr(module, method)(batch)


@pytest.mark.parametrize("name", NAMES)
def test_output_and_component_shapes(name: str) -> None:
    module = FACTORIES[name]()
    module.reset(0)
    batch = random_batch(np.random.default_rng(1), n_steps=5, n_envs=3)
    out = module.compute(batch)
    assert out.shape == (5, 3)
    assert out.dtype == np.float64
    assert set(module.components) == set(type(module).component_names)
    for value in module.components.values():
        assert value.shape == (5, 3)


@pytest.mark.parametrize("name", NAMES)
def test_same_seed_two_instances_identical(name: str) -> None:
    batches = batch_stream(3, 6)
    a, b = FACTORIES[name](), FACTORIES[name]()
    a.reset(7)
    b.reset(7)
    for x, y in zip(run(a, batches), run(b, batches), strict=True):
        np.testing.assert_array_equal(x, y)
    for key in a.components:
        np.testing.assert_array_equal(a.components[key], b.components[key])


@pytest.mark.parametrize("name", ["icm", "rnd"])
def test_different_seed_differs(name: str) -> None:
    batches = batch_stream(3, 2)
    a, b = FACTORIES[name](), FACTORIES[name]()
    a.reset(1)
    b.reset(2)
    assert not np.array_equal(run(a, batches)[0], run(b, batches)[0])


@pytest.mark.parametrize("name", NAMES)
def test_state_dict_round_trip_continues_identically(name: str) -> None:
    batches = batch_stream(5, 8)
    a = FACTORIES[name](decay=0.1, normalize=True)
    a.reset(11)
    run(a, batches[:4])
    state = a.state_dict()
    b = FACTORIES[name](decay=0.1, normalize=True)
    b.load_state_dict(state)
    assert b.n_updates == a.n_updates == 4
    assert b.current_weight == a.current_weight
    for x, y in zip(run(a, batches[4:]), run(b, batches[4:]), strict=True):
        np.testing.assert_array_equal(x, y)
    for key in a.components:
        np.testing.assert_array_equal(a.components[key], b.components[key])


@pytest.mark.parametrize("name", NAMES)
def test_state_dict_is_a_snapshot(name: str) -> None:
    """Training after state_dict() leaves the saved state unchanged."""
    batches = batch_stream(5, 6)
    a = FACTORIES[name]()
    a.reset(0)
    run(a, batches[:2])
    state = a.state_dict()
    run(a, batches[2:4])  # a moves on
    b, c = FACTORIES[name](), FACTORIES[name]()
    b.load_state_dict(state)
    c.reset(0)
    run(c, batches[:2])
    for x, y in zip(run(b, batches[4:]), run(c, batches[4:]), strict=True):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("name", NAMES)
def test_load_state_dict_rejects_other_module(name: str) -> None:
    other = "count" if name != "count" else "sge"
    src = FACTORIES[other]()
    src.reset(0)
    module = FACTORIES[name]()
    with pytest.raises(ConfigError, match=r"state\['name'\]"):
        module.load_state_dict(src.state_dict())
    with pytest.raises(ConfigError, match="state must be"):
        module.load_state_dict({"bad": 1})


@pytest.mark.parametrize("name", NAMES)
def test_weight_scales_output(name: str) -> None:
    batch = random_batch(np.random.default_rng(2))
    a, b = FACTORIES[name](weight=1.0), FACTORIES[name](weight=2.5)
    a.reset(0)
    b.reset(0)
    x, y = a.compute(batch), b.compute(batch)
    assert np.any(x != 0)
    np.testing.assert_allclose(y, 2.5 * x, rtol=1e-12)
    # components are the raw streams: the weight leaves them alone
    for key in a.components:
        np.testing.assert_array_equal(a.components[key], b.components[key])


@pytest.mark.parametrize("name", NAMES)
def test_decay_shrinks_weight_per_update(name: str) -> None:
    batches = batch_stream(4, 3)
    a, b = FACTORIES[name](), FACTORIES[name](decay=0.5)
    a.reset(0)
    b.reset(0)
    for u, (x, y) in enumerate(zip(run(a, batches), run(b, batches), strict=True)):
        np.testing.assert_allclose(y, 0.5**u * x, rtol=1e-12)
    assert b.current_weight == pytest.approx(0.5**3)
    assert a.current_weight == 1.0


# RND divides by the std of the discounted intrinsic return instead (test_rnd_reward).
@pytest.mark.parametrize("name", [n for n in NAMES if n != "rnd"])
def test_normalize_divides_by_running_std(name: str) -> None:
    batches = batch_stream(6, 4)
    a, b = FACTORIES[name](normalize=False), FACTORIES[name](normalize=True)
    a.reset(0)
    b.reset(0)
    moments = RunningMoments.initial()
    for x, y in zip(run(a, batches), run(b, batches), strict=True):
        moments = update_moments(moments, x)
        np.testing.assert_allclose(y, x / np.sqrt(moments.var + 1e-8), rtol=1e-10)
        assert not np.allclose(x, y)
    assert b.moments == moments


@pytest.mark.parametrize("name", NAMES)
def test_invalid_transitions_are_skipped(name: str) -> None:
    rng = np.random.default_rng(8)
    full = random_batch(rng, n_steps=3, n_envs=2)
    valid = np.array([[True, False], [True, True], [False, True]])
    masked = TransitionBatch(
        full.obs, full.actions, full.next_obs, sensors=full.sensors, valid=valid
    )
    module = FACTORIES[name]()
    module.reset(0)
    out = module.compute(masked)
    assert np.all(out[~valid] == 0.0)
    for value in module.components.values():
        assert np.all(np.isnan(value[~valid]))
        assert np.all(np.isfinite(value[valid]))


@pytest.mark.parametrize("name", NAMES)
def test_update_of_all_invalid_batch_only_advances_decay(name: str) -> None:
    batches = batch_stream(2, 3)
    a, b = FACTORIES[name](), FACTORIES[name]()
    a.reset(0)
    b.reset(0)
    b0 = batches[0]
    dead = TransitionBatch(
        b0.obs, b0.actions, b0.next_obs, sensors=b0.sensors, valid=np.zeros((4, 2), bool)
    )
    b.update(dead)
    assert b.n_updates == 1
    b._n_updates = 0  # undo the decay step to compare the learned state only
    for x, y in zip(run(a, batches), run(b, batches), strict=True):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("name", NAMES)
def test_compute_rejects_non_batch(name: str) -> None:
    module = FACTORIES[name]()
    module.reset(0)
    with pytest.raises(InputError, match="batch must be a TransitionBatch"):
        module.compute({"obs": 1})  # type: ignore[arg-type]


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("weight", float("nan")),
        ("weight", "1"),
        ("decay", 1.0),
        ("decay", -0.1),
        ("normalize", 1),
    ],
)
def test_base_config_errors_name_field(name: str, field: str, value: object) -> None:
    with pytest.raises(ConfigError, match=field):
        FACTORIES[name](**{field: value})


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"seed": -1}, "seed"), ({"seed": 1.5}, "seed"), ({"n_envs": 0}, "n_envs")],
)
def test_reset_arg_errors(name: str, kwargs: dict[str, object], field: str) -> None:
    module = FACTORIES[name]()
    with pytest.raises(ConfigError, match=field):
        module.reset(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize("name", NAMES)
def test_reset_without_seed_draws_one(name: str) -> None:
    module = FACTORIES[name]()
    module.reset()
    assert isinstance(module.seed, int)
    assert module.ready


def test_constructor_builds_nothing() -> None:
    """No networks before reset (they are built from the reset seed)."""
    icm, rnd = FACTORIES["icm"](), FACTORIES["rnd"]()
    assert isinstance(icm, IntrinsicReward)
    assert not icm.ready and not rnd.ready
    assert icm._nets == {}
    assert rnd._target is None and rnd._predictor is None


def test_import_without_torch_is_lazy() -> None:
    """``import sgeval.rewards`` in a fresh interpreter does not import torch."""
    import subprocess

    code = "import sys, sgeval.rewards; print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_missing_torch_error_says_how_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    from sgeval.rewards._torch import import_torch

    monkeypatch.setitem(sys.modules, "torch", None)  # makes the import raise ImportError
    with pytest.raises(ImportError, match=r"pip install sgeval\[torch\]"):
        import_torch()
    module = FACTORIES["icm"]()  # constructing still works without torch
    with pytest.raises(ImportError, match=r"sgeval\[torch\]"):
        module.reset(0)
