"""Property tests: SensorEvaluator's records stay in range for random streams
(|psi| up to 1e6), for every method and predictor, without a single warning."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from sgeval.evaluators import METHODS, REGISTER, SensorEvaluator, apply_reading, constants_for

pytestmark = pytest.mark.filterwarnings("error")

PREDICTORS = ["last", "mean", "svr"]

psi_values = st.one_of(
    st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False),
    st.sampled_from([0.0, 1.0, -1.0, 10.0, -10.0, 1e6, -1e6]),  # repeats and edges
)
action = st.lists(psi_values, min_size=1, max_size=25)
streams = st.lists(action, min_size=1, max_size=4)

INDICES = ("ES", "EP", "ET", "EC", "EF", "E")


def _check(method: str, rec: object, R: float) -> None:
    for k in INDICES:
        v = np.asarray(getattr(rec, k))
        if method == "previous" and k in ("EC", "EF"):
            assert np.all(np.isnan(v))
            continue
        assert not np.any(np.isnan(v)), k
        assert np.all((v >= 0.0) & (v <= 1.0)), (k, v)
    dG = np.asarray(rec.dG)  # type: ignore[attr-defined]
    if method == "proposed":
        assert np.all(np.isfinite(dG))
    assert -1.0 <= R <= 1.0
    assert np.isfinite(R)


@pytest.mark.parametrize("predictor", PREDICTORS)
@pytest.mark.parametrize("method", METHODS)
@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stream=streams)
# a tiny but non-zero spread of the inputs (found by hypothesis for the SVR)
@example(stream=[[0.0, 1.7554336979636665e-155, 1.0, 0.0]])
def test_records_stay_in_range(method: str, predictor: str, stream: list[list[float]]) -> None:
    ev = SensorEvaluator(method, predictor=predictor)
    for psis in stream:
        R, rec = ev.evaluate_action(np.array(psis))
        _check(method, rec, R)


@pytest.mark.parametrize("method", METHODS)
@settings(max_examples=50, deadline=None)
@given(
    stream=streams,
    rid=st.sampled_from(sorted(REGISTER)),
    data=st.data(),
)
def test_records_stay_in_range_under_every_reading(
    method: str, stream: list[list[float]], rid: str, data: st.DataObject
) -> None:
    reading = data.draw(st.sampled_from(sorted(REGISTER[rid].readings)))
    c = apply_reading(constants_for(method)(), rid, reading)
    ev = SensorEvaluator(method, predictor="last", constants=c)
    for psis in stream:
        ev.begin_action()
        for p in psis:
            r = ev.observe(p)
            assert all(0.0 <= getattr(r, k) <= 1.0 for k in INDICES if not np.isnan(getattr(r, k)))
        R = ev.end_action()
        assert -1.0 <= R <= 1.0
