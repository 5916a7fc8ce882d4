"""BatchedSensorEvaluator: parallel actions equal the one-by-one loop exactly."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sgeval.errors import ConfigError, InputError, LifecycleError, PredictorError
from sgeval.evaluators import BatchedSensorEvaluator, SensorEvaluator
from sgeval.predictors import make_predictor

FIELDS = ("psi", "f", "D", "dG", "ES", "EP", "ET", "EC", "EF", "E")


def make(method: str, predictor: str, engine: str | None, n: int) -> list[SensorEvaluator]:
    def pred() -> object:
        return make_predictor(predictor, engine=engine) if engine else make_predictor(predictor)

    return [SensorEvaluator(method, predictor=pred()) for _ in range(n)]


def schedule(n_envs: int, steps: int, seed: int) -> list[list[np.ndarray | None]]:
    """Per step, one action per env: amplitudes and lengths vary, some envs skip."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(steps):
        row: list[np.ndarray | None] = []
        for e in range(n_envs):
            if rng.uniform() < 0.15:
                row.append(None)
            else:
                amp = (0.5, 2.5, 9.5)[e % 3]
                row.append(amp * rng.uniform(-1.0, 1.0, int(rng.integers(1, 101))))
        out.append(row)
    return out


def assert_same(a: tuple[float, object] | None, b: tuple[float, object] | None) -> None:
    assert (a is None) == (b is None)
    if a is None or b is None:
        return
    assert a[0] == b[0]
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(a[1], name), getattr(b[1], name))


@pytest.mark.parametrize("method", ["previous", "prototype", "proposed"])
@pytest.mark.parametrize(
    ("predictor", "engine"), [("svr", "exact"), ("svr", "fast"), ("last", None)]
)
def test_batched_equals_loop(method: str, predictor: str, engine: str | None) -> None:
    n_envs = 6
    loop = make(method, predictor, engine, n_envs)
    batch = BatchedSensorEvaluator(make(method, predictor, engine, n_envs), jobs=2)
    for row in schedule(n_envs, 3, seed=len(method)):
        got = batch.evaluate_actions(row)
        for e, psis in enumerate(row):
            ref = None if psis is None else loop[e].evaluate_action(psis)
            assert_same(got[e], ref)
    for ev, ref in zip(batch.evaluators, loop, strict=True):
        assert ev.n_actions == ref.n_actions
    batch.close()


def test_sixteen_envs_and_jobs_one_agree() -> None:
    rows = schedule(16, 2, seed=3)
    a = BatchedSensorEvaluator(make("proposed", "svr", "exact", 16))
    b = BatchedSensorEvaluator(make("proposed", "svr", "exact", 16), jobs=1)
    with a, b:
        for row in rows:
            for x, y in zip(a.evaluate_actions(row), b.evaluate_actions(row), strict=True):
                assert_same(x, y)


def test_bad_action_changes_nothing() -> None:
    batch = BatchedSensorEvaluator(make("proposed", "svr", "fast", 3), jobs=2)
    ref = make("proposed", "svr", "fast", 3)
    good = [np.linspace(-1, 1, 20), np.linspace(0, 2, 30), np.ones(5)]
    for bad in (np.array([1.0, np.nan]), np.zeros((2, 2)), np.zeros(0), "abc"):
        with pytest.raises(InputError, match=r"actions\[1\]"):
            batch.evaluate_actions([good[0], bad, good[2]])
    with pytest.raises(InputError, match="one per evaluator"):
        batch.evaluate_actions(good[:2])
    # nothing moved: the next step equals a fresh loop's first step
    got = batch.evaluate_actions(good)
    for e in range(3):
        assert_same(got[e], ref[e].evaluate_action(good[e]))


def test_open_action_is_refused() -> None:
    evs = make("previous", "last", None, 2)
    batch = BatchedSensorEvaluator(evs)
    evs[1].begin_action()
    with pytest.raises(LifecycleError, match=r"evaluators\[1\]"):
        batch.evaluate_actions([np.ones(3), np.ones(3)])
    assert evs[0].n_actions == 0  # the first one was not evaluated either


def test_config_errors() -> None:
    ev = SensorEvaluator("previous", predictor="last")
    with pytest.raises(ConfigError, match="non-empty"):
        BatchedSensorEvaluator([])
    with pytest.raises(ConfigError, match=r"evaluators\[1\]"):
        BatchedSensorEvaluator([ev, "x"])  # type: ignore[list-item]
    with pytest.raises(ConfigError, match="distinct objects"):
        BatchedSensorEvaluator([ev, ev])
    shared = make_predictor("last")
    with pytest.raises(ConfigError, match="distinct predictor"):
        BatchedSensorEvaluator([SensorEvaluator("previous", predictor=shared) for _ in range(2)])
    with pytest.raises(ConfigError, match="jobs"):
        BatchedSensorEvaluator([ev], jobs=0)
    assert repr(BatchedSensorEvaluator([ev], jobs=3)) == "BatchedSensorEvaluator(n=1, jobs=3)"


@settings(max_examples=15, deadline=None)
@given(
    lengths=st.lists(st.one_of(st.none(), st.integers(1, 40)), min_size=1, max_size=5),
    seed=st.integers(0, 2**16),
)
def test_property_batched_equals_loop(lengths: list[int | None], seed: int) -> None:
    rng = np.random.default_rng(seed)
    row = [None if n is None else rng.uniform(-3, 3, n) for n in lengths]
    batch = BatchedSensorEvaluator(make("proposed", "svr", "fast", len(row)), jobs=2)
    loop = make("proposed", "svr", "fast", len(row))
    with batch:
        for _ in range(2):
            got = batch.evaluate_actions(row)
            for e, psis in enumerate(row):
                assert_same(got[e], None if psis is None else loop[e].evaluate_action(psis))


def test_sge_reward_with_several_envs_equals_the_loop() -> None:
    from sgeval.rewards import SGEReward
    from sgeval.rewards.base import TransitionBatch

    n_envs, n_steps, n = 5, 2, 60
    rng = np.random.default_rng(8)
    sensors = rng.uniform(-2.5, 2.5, (n_steps, n_envs, n))
    valid = np.ones((n_steps, n_envs), dtype=np.bool_)
    valid[0, 2] = valid[1, 4] = False
    zeros = np.zeros((n_steps, n_envs))
    module = SGEReward(predictor="svr")
    module.reset(0, n_envs=n_envs)
    ref = [SensorEvaluator("proposed", predictor="svr") for _ in range(n_envs)]
    for _ in range(2):  # two batches: the stream continues across them
        out = module.compute(TransitionBatch(zeros, zeros, zeros, sensors=sensors, valid=valid))
        for t in range(n_steps):
            for e in range(n_envs):
                if not valid[t, e]:
                    assert out[t, e] == 0.0 or np.isnan(module.components["R"][t, e])
                    continue
                R, rec = ref[e].evaluate_action(sensors[t, e])
                assert module.components["R"][t, e] == R
                assert module.components["E"][t, e] == np.mean(rec.E)


class FailingPredictor:
    """A predictor whose forecast is NaN, or that raises ``exc``."""

    def __init__(self, name: str, exc: BaseException | None = None) -> None:
        self.name, self.exc = name, exc

    def reset(self) -> None:
        pass

    def predict_next(self) -> float:
        if self.exc is not None:
            raise self.exc
        return float("nan")

    def update(self, psi: float) -> None:
        pass

    def __repr__(self) -> str:
        return self.name


def test_failures_raise_the_first_in_evaluator_order() -> None:
    evs = make("proposed", "last", None, 6)
    for e in (4, 2):
        evs[e] = SensorEvaluator("proposed", predictor=FailingPredictor(f"failing{e}"))
    ref = make("proposed", "last", None, 6)
    row = [np.linspace(-1.0, 1.0, 10 + e) for e in range(6)]
    with BatchedSensorEvaluator(evs, jobs=2) as batch:
        for _ in range(2):  # the second call orders the work by the first one's times
            with pytest.raises(PredictorError, match="failing2"):
                batch.evaluate_actions(row)
            for e in (0, 1, 3, 5):  # the others evaluated their actions
                ref[e].evaluate_action(row[e])
                assert evs[e].n_actions == ref[e].n_actions
                assert evs[e].state_dict()["mu_E"] == ref[e].state_dict()["mu_E"]
            assert evs[2].n_actions == evs[4].n_actions == 0
            assert not evs[2].in_action and not evs[4].in_action


def test_an_interrupt_stops_and_leaves_unstarted_evaluators_unchanged() -> None:
    n = 8
    evs = make("proposed", "svr", "fast", n)
    evs[1] = SensorEvaluator("proposed", predictor=FailingPredictor("ctrl-c", KeyboardInterrupt()))
    row = [np.linspace(-1.0, 1.0, 50) for _ in range(n)]
    batch = BatchedSensorEvaluator(evs, jobs=2)
    with pytest.raises(KeyboardInterrupt):
        batch.evaluate_actions(row)
    assert evs[1].n_actions == 0 and not evs[1].in_action
    ref = make("proposed", "svr", "fast", 1)[0]
    ref.evaluate_action(row[0])
    for e in range(n):
        if e == 1:
            continue
        assert evs[e].n_actions in (0, 1)  # evaluated in full, or not started
        assert not evs[e].in_action
        if evs[e].n_actions == 1:
            assert evs[e].state_dict()["mu_E"] == ref.state_dict()["mu_E"]
    # the batch stays usable: the others evaluate their next action
    evs[1].predictor = make_predictor("last")
    out = batch.evaluate_actions(row)
    assert all(o is not None for o in out)
    batch.close()


def test_more_jobs_than_actions() -> None:
    loop = make("previous", "last", None, 3)
    with BatchedSensorEvaluator(make("previous", "last", None, 3), jobs=8) as batch:
        row = [np.ones(4), None, np.arange(3.0)]
        for e, got in enumerate(batch.evaluate_actions(row)):
            assert_same(got, None if row[e] is None else loop[e].evaluate_action(row[e]))
