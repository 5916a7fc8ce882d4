"""Registration of the Gymnasium ids."""

from __future__ import annotations

import importlib
import pickle

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sgeval.envs
from sgeval.envs import ENV_IDS, NoisyTVGrid, VibrationCorridor, VibrationGrid
from sgeval.errors import InputError


def test_ids_registered() -> None:
    assert set(ENV_IDS) == {
        "sgeval/VibrationCorridor-v0",
        "sgeval/VibrationGrid-v0",
        "sgeval/NoisyTVGrid-v0",
    }
    for env_id in ENV_IDS:
        assert env_id in gym.registry
    classes = {
        "sgeval/VibrationCorridor-v0": VibrationCorridor,
        "sgeval/VibrationGrid-v0": VibrationGrid,
        "sgeval/NoisyTVGrid-v0": NoisyTVGrid,
    }
    for env_id, cls in classes.items():
        env = gym.make(env_id)
        assert isinstance(env.unwrapped, cls)
        assert env.spec is not None and env.spec.max_episode_steps is None
        env.close()


def test_double_registration_is_harmless() -> None:
    specs = {env_id: gym.spec(env_id) for env_id in ENV_IDS}
    sgeval.envs.register_envs()
    importlib.reload(sgeval.envs)
    assert {env_id: gym.spec(env_id) for env_id in ENV_IDS} == specs


def test_make_passes_kwargs() -> None:
    env = gym.make("sgeval/VibrationGrid-v0", switch_after=7, n_inputs=3)
    grid = env.unwrapped
    assert isinstance(grid, VibrationGrid) and grid.switch_after == 7
    _, info = env.reset(seed=0)
    assert info["sensor"].shape == (3,)


def test_envs_pickle_and_continue_identically() -> None:
    for env in (VibrationCorridor(), VibrationGrid(), NoisyTVGrid()):
        env.reset(seed=4)
        env.step(0)
        clone = pickle.loads(pickle.dumps(env))
        a = env.step(0)
        b = clone.step(0)
        np.testing.assert_array_equal(a[4]["sensor"], b[4]["sensor"])
        assert a[1:4] == b[1:4]


_ACTIONS = st.one_of(
    st.integers(min_value=-(2**70), max_value=2**70),
    st.integers(min_value=-3, max_value=6),
    st.integers(min_value=-3, max_value=6).map(np.int64),
    st.integers(min_value=-3, max_value=6).map(np.int32),
    st.integers(min_value=0, max_value=6).map(np.uint8),
    st.integers(min_value=-3, max_value=6).map(lambda v: np.array(v, dtype=np.int64)),
    st.integers(min_value=-3, max_value=6).map(lambda v: np.array([v])),
    st.booleans(),
    st.booleans().map(np.bool_),
    st.floats(allow_nan=True),
    st.sampled_from([None, "1", 1.0, np.float64(1.0)]),
)


@pytest.mark.parametrize("env_id", ENV_IDS)
@settings(max_examples=150, deadline=None)
@given(action=_ACTIONS)
def test_step_accepts_exactly_the_action_space(env_id: str, action: object) -> None:
    """The action check (with its fast path for int and np.int64) takes what
    ``Discrete.contains`` takes, bools excepted, and a rejected action changes nothing."""
    env = gym.make(env_id, disable_env_checker=True).unwrapped
    env.reset(seed=0)
    expected = not isinstance(action, bool | np.bool_) and env.action_space.contains(action)
    before = (env.cell, env.steps)
    if expected:
        env.step(action)
        assert env.steps == 1
    else:
        with pytest.raises(InputError, match="action must be an element of Discrete"):
            env.step(action)
        assert (env.cell, env.steps) == before
    env.close()
