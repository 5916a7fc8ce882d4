"""TransitionBatch: shapes, validation, from_single, concatenate."""

from __future__ import annotations

import numpy as np
import pytest

from sgeval.errors import InputError
from sgeval.rewards import TransitionBatch


def _arrays(n_steps: int = 3, n_envs: int = 2) -> dict[str, np.ndarray]:
    return {
        "obs": np.zeros((n_steps, n_envs, 4)),
        "actions": np.zeros((n_steps, n_envs), dtype=np.int64),
        "next_obs": np.ones((n_steps, n_envs, 4)),
    }


def test_shapes_and_properties() -> None:
    b = TransitionBatch(**_arrays(), sensors=np.zeros((3, 2, 7)))
    assert (b.n_steps, b.n_envs, b.obs_shape) == (3, 2, (4,))
    assert b.valid_mask.shape == (3, 2) and b.valid_mask.all()
    assert b.info(0, 1) == {}
    assert b.sensors is not None and b.sensors.dtype == np.float64


def test_discrete_obs_have_empty_obs_shape() -> None:
    b = TransitionBatch(
        obs=np.zeros((2, 3), int), actions=np.zeros((2, 3)), next_obs=np.ones((2, 3))
    )
    assert b.obs_shape == ()


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("obs", np.zeros(3)),
        ("actions", np.zeros((3, 5))),
        ("actions", np.zeros(3)),
        ("next_obs", np.zeros((3, 2, 5))),
        ("sensors", np.zeros((3, 2))),
        ("sensors", np.zeros((2, 2, 4))),
        ("valid", np.ones((3, 2), dtype=int)),
        ("valid", np.ones((3, 1), dtype=bool)),
        ("infos", [[{}, {}]]),
        ("infos", [[{}, {}], [{}, {}], [{}]]),
        ("infos", [[{}, {}], [{}, {}], [{}, 3]]),
        ("infos", {"a": 1}),
        ("obs", [[1, 2], [3]]),
        ("obs", np.array([[None, 1]], dtype=object)),
    ],
)
def test_bad_field_raises_input_error_naming_it(field: str, value: object) -> None:
    kwargs: dict[str, object] = dict(_arrays())
    kwargs[field] = value
    with pytest.raises(InputError, match=field):
        TransitionBatch(**kwargs)  # type: ignore[arg-type]


def test_error_message_gives_shape_received() -> None:
    kwargs = dict(_arrays())
    kwargs["next_obs"] = np.zeros((3, 2, 5))
    with pytest.raises(InputError, match=r"\(3, 2, 5\)"):
        TransitionBatch(**kwargs)


def test_from_single_adds_two_axes() -> None:
    b = TransitionBatch.from_single(
        np.arange(4.0), 2, np.arange(4.0) + 1, info={"k": 1}, sensors=[0.1, 0.2, 0.3]
    )
    assert b.obs.shape == (1, 1, 4)
    assert b.actions.shape == (1, 1)
    assert b.sensors is not None and b.sensors.shape == (1, 1, 3)
    assert b.info(0, 0) == {"k": 1}
    d = TransitionBatch.from_single(3, 1, 4)  # Discrete obs
    assert d.obs.shape == (1, 1) and d.obs_shape == ()


def test_from_single_rejects_2d_sensors() -> None:
    with pytest.raises(InputError, match="sensors"):
        TransitionBatch.from_single(0, 0, 1, sensors=np.zeros((2, 2)))


def test_concatenate_joins_steps() -> None:
    a = TransitionBatch(**_arrays(2), sensors=np.zeros((2, 2, 5)), infos=[[{}, {}]] * 2)
    b = TransitionBatch(
        **_arrays(1),
        sensors=np.ones((1, 2, 5)),
        infos=[[{"x": 1}, {}]],
        valid=np.array([[False, True]]),
    )
    c = TransitionBatch.concatenate([a, b])
    assert c.n_steps == 3
    assert c.sensors is not None and c.sensors.shape == (3, 2, 5)
    assert c.info(2, 0) == {"x": 1}
    np.testing.assert_array_equal(c.valid_mask[:, 0], [True, True, False])
    # sensors of different lengths are dropped, missing infos give None
    d = TransitionBatch(**_arrays(1), sensors=np.ones((1, 2, 4)))
    e = TransitionBatch.concatenate([a, d])
    assert e.sensors is None and e.infos is None and e.valid is None
    assert TransitionBatch.concatenate([a]) is a
    with pytest.raises(InputError, match="batches"):
        TransitionBatch.concatenate([])
