"""Running moments: known answers and a property against NumPy."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sgeval.errors import InputError
from sgeval.rewards.moments import (
    PRIOR_COUNT,
    RunningMoments,
    combine_moments,
    moments_std,
    update_moments,
)


def test_initial_is_the_prior() -> None:
    m = RunningMoments.initial()
    assert (m.mean, m.var, m.count) == (0.0, 1.0, PRIOR_COUNT)
    assert moments_std(m) == pytest.approx(np.sqrt(1.0 + 1e-8))


def test_known_answer() -> None:
    m = update_moments(RunningMoments.initial(), [1.0, 2.0, 3.0, 4.0])
    assert m.mean == pytest.approx(2.5, rel=1e-4)
    assert m.var == pytest.approx(1.25, rel=1e-3)
    assert m.count == pytest.approx(4 + PRIOR_COUNT)


def test_empty_update_is_identity_and_nonfinite_rejected() -> None:
    m = RunningMoments.initial()
    assert update_moments(m, []) is m
    with pytest.raises(InputError, match="values"):
        update_moments(m, [1.0, np.inf])


def test_dict_round_trip() -> None:
    m = update_moments(RunningMoments.initial(), [0.5, -2.0])
    assert RunningMoments.from_dict(m.to_dict()) == m


@settings(max_examples=50, deadline=None)
@given(
    st.lists(
        st.lists(st.floats(-1e3, 1e3, allow_nan=False), min_size=1, max_size=20),
        min_size=1,
        max_size=6,
    )
)
def test_chunked_updates_match_numpy(chunks: list[list[float]]) -> None:
    m = RunningMoments(mean=0.0, var=0.0, count=0.0)  # empty, no prior
    for chunk in chunks:
        m = update_moments(m, chunk)
    flat = np.concatenate([np.asarray(c) for c in chunks])
    assert m.mean == pytest.approx(flat.mean(), abs=1e-6)
    assert m.var == pytest.approx(flat.var(), rel=1e-6, abs=1e-6)


def test_combine_is_elementwise_on_arrays() -> None:
    a, b = np.array([[0.0, 1.0], [2.0, 3.0]]), np.array([[4.0, 5.0]])
    mean, var, count = combine_moments(a.mean(0), a.var(0), 2.0, b.mean(0), b.var(0), 1.0)
    full = np.vstack([a, b])
    np.testing.assert_allclose(mean, full.mean(0))
    np.testing.assert_allclose(var, full.var(0))
    assert count == 3.0


@pytest.mark.parametrize(
    ("key", "value"), [("mean", 1e200), ("var", 1e250), ("count", 1e30), ("mean", -1e101)]
)
def test_moments_state_out_of_the_reachable_range_is_refused(key: str, value: float) -> None:
    # found by the fuzz suite: a finite mean of 1e200 was accepted, and the next update
    # raised OverflowError from delta**2
    state = {**RunningMoments.initial().to_dict(), key: value}
    with pytest.raises(InputError, match=key):
        RunningMoments.from_dict(state)


def test_moments_update_at_the_bounds_stays_finite() -> None:
    m = RunningMoments.from_dict({"mean": 1e100, "var": 1e200, "count": 2.0**53})
    out = update_moments(m, [-1e100, 1e100])
    assert np.isfinite([out.mean, out.var, out.count]).all()
