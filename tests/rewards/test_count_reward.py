"""CountReward: known answers of the 1/sqrt(n) bonus."""

from __future__ import annotations

import numpy as np
import pytest

from sgeval.errors import ConfigError, InputError
from sgeval.rewards import CountReward, TransitionBatch, default_key


def _single(state: object) -> TransitionBatch:
    return TransitionBatch.from_single(0, 0, state)


def test_first_visit_gives_one_then_one_over_sqrt_n() -> None:
    m = CountReward()
    m.reset(0)
    seen = []
    for _ in range(4):
        b = _single(3)
        seen.append(float(m.compute(b)[0, 0]))
        m.update(b)
    np.testing.assert_allclose(seen, 1 / np.sqrt([1, 2, 3, 4]))
    assert m.counts == {3: 4}
    assert m.components["count"][0, 0] == 4.0


def test_compute_does_not_count_update_does() -> None:
    m = CountReward()
    m.reset(0)
    b = _single(1)
    assert m.compute(b)[0, 0] == m.compute(b)[0, 0] == 1.0
    m.update(b)
    assert m.compute(b)[0, 0] == pytest.approx(1 / np.sqrt(2))


def test_counts_next_obs_not_obs() -> None:
    m = CountReward()
    m.reset(0)
    m.update(TransitionBatch.from_single(5, 0, 6))
    assert m.counts == {6: 1}


def test_repeat_within_one_batch_both_get_one() -> None:
    m = CountReward()
    m.reset(0)
    b = TransitionBatch(np.zeros((2, 1)), np.zeros((2, 1)), np.full((2, 1), 4))
    np.testing.assert_array_equal(m.compute(b), [[1.0], [1.0]])
    m.update(b)
    assert m.counts == {4: 2}


def test_array_obs_key_and_custom_key() -> None:
    assert default_key(np.array([1.0, 2.0])) == (1.0, 2.0)
    assert default_key(np.int64(3)) == 3
    m = CountReward(key=lambda obs: int(np.sum(obs) > 0))  # two buckets
    m.reset(0)
    b = TransitionBatch(
        np.zeros((2, 1, 2)), np.zeros((2, 1)), np.array([[[1.0, 1.0]], [[2.0, 0.0]]])
    )
    m.update(b)
    assert m.counts == {1: 2}
    plain = CountReward()
    plain.reset(0)
    plain.update(b)
    assert plain.counts == {(1.0, 1.0): 1, (2.0, 0.0): 1}


def test_reset_clears_counts() -> None:
    m = CountReward()
    m.reset(0)
    m.update(_single(2))
    m.reset(0)
    assert m.counts == {}


def test_bad_key_errors() -> None:
    with pytest.raises(ConfigError, match="key"):
        CountReward(key=3)  # type: ignore[arg-type]
    m = CountReward(key=lambda obs: [1])  # unhashable
    m.reset(0)
    with pytest.raises(InputError, match="hashable"):
        m.compute(_single(1))
