"""Issue 12, friction 6: sensor adapters for envs without a sensor (sgeval.adapters)."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sgeval.envs  # noqa: F401  (registers the sgeval envs)
from sgeval.adapters import FrameSkipSensor, MotionSensor, ObservationSensor, min_inputs
from sgeval.errors import ConfigError, InputError
from sgeval.evaluators import MultiSensorEvaluator
from sgeval.predictors import make_predictor
from sgeval.rewards import SGEReward
from sgeval.wrappers import IntrinsicRewardWrapper


def test_min_inputs_of_the_papers_svr_is_three() -> None:
    assert min_inputs() == 3
    assert min_inputs(make_predictor("svr", window=4, min_samples=2)) == 7


def test_observation_sensor_picks_dimensions_and_warns_once() -> None:
    sensor = ObservationSensor(keys=["features"], indices=[0, 2])
    obs = {"cell": 3, "features": np.array([0.5, 0.25, -1.0])}
    with pytest.warns(UserWarning, match=r"1 input\(s\) per action.*FrameSkipSensor"):
        out = sensor(obs, {})
    np.testing.assert_array_equal(out, [[0.5], [-1.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sensor(obs, {})  # only once
    np.testing.assert_array_equal(ObservationSensor().values(np.arange(3)), [0.0, 1.0, 2.0])
    with pytest.raises(InputError, match="no key"):
        sensor.values({"cell": 1})
    with pytest.raises(InputError, match="out of range"):
        ObservationSensor(indices=[5]).values(np.zeros(3))
    with pytest.raises(ConfigError, match="keys"):
        ObservationSensor(keys="features")  # type: ignore[arg-type]


def test_frame_skip_of_observation_sensor_gives_one_row_per_sensor() -> None:
    env = FrameSkipSensor(gym.make("CartPole-v1"), skip=5, read=ObservationSensor(indices=[0, 2]))
    env.reset(seed=0)
    obs, reward, _, _, info = env.step(1)
    assert info["sensor"].shape == (2, 5)
    assert reward == 5.0  # five sub-steps of CartPole's +1
    np.testing.assert_allclose(info["sensor"][:, -1], obs[[0, 2]])
    # the rows go through the multi-sensor evaluator (A11), one evaluator per dimension
    ev = MultiSensorEvaluator(2, method="proposed", predictor="last")
    R, records = ev.evaluate_action(info["sensor"])
    assert -1.0 <= R <= 1.0 and len(records) == 2


def test_frame_skip_stops_at_the_episode_end_and_joins_info_sensors() -> None:
    env = FrameSkipSensor(
        gym.make("sgeval/VibrationCorridor-v0", layout="SsmG", n_inputs=4), skip=8
    )
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(0)
    assert terminated and info["sensor"].shape == (3 * 4,)  # 3 moves reach G
    with pytest.warns(UserWarning, match="skip >= 3"):
        FrameSkipSensor(gym.make("CartPole-v1"), skip=2, read=lambda o, i: o[0])


def test_motion_sensor_known_answer_without_noise() -> None:
    """Start moving: |a| = 1; same speed: 0; stop at a wall: |a| = 1."""
    env = MotionSensor(
        gym.make("sgeval/VibrationCorridor-v0", layout="SssG", n_inputs=1), n_inputs=10, noise=0.0
    )
    _, info = env.reset(seed=0)
    np.testing.assert_array_equal(info["sensor"], np.zeros(10))
    _, _, _, _, info = env.step(0)
    assert info["sensor"].shape == (10,)
    assert abs(info["sensor"].mean() - 1.0) < 1e-2  # the half-sine pulse's mean is |a|
    assert np.all(info["sensor"] > 0)
    _, _, _, _, info = env.step(0)
    np.testing.assert_allclose(info["sensor"], 0.0, atol=1e-12)


def test_motion_sensor_noise_is_seeded() -> None:
    def readings(seed: int) -> np.ndarray:
        env = MotionSensor(gym.make("sgeval/VibrationGrid-v0"), n_inputs=6, noise=0.1)
        env.reset(seed=seed)
        return np.concatenate([env.step(a)[4]["sensor"] for a in [1, 1, 2, 0]])

    np.testing.assert_array_equal(readings(3), readings(3))
    assert not np.array_equal(readings(3), readings(4))


def test_motion_sensor_warns_on_too_few_inputs_and_needs_a_position() -> None:
    with pytest.warns(UserWarning, match=r"1 input\(s\).*n_inputs >= 3"):
        MotionSensor(gym.make("sgeval/VibrationGrid-v0"), n_inputs=1)
    env = MotionSensor(gym.make("CartPole-v1"))
    with pytest.raises(ConfigError, match="position_fn"):
        env.reset(seed=0)


def test_sge_on_cartpole_through_the_motion_sensor() -> None:
    env = IntrinsicRewardWrapper(
        MotionSensor(
            gym.make("CartPole-v1"), n_inputs=20, position_fn=lambda e, obs, info: obs[:1], seed=0
        ),
        SGEReward(predictor="last"),
    )
    env.reset(seed=0)
    for _ in range(5):
        _, _, term, _, info = env.step(env.action_space.sample())
        assert -1.0 <= info["intrinsic"] <= 1.0
        assert 0.0 <= info["sge"]["fear_strength"] <= 1.0
        if term:
            break


def test_observation_sensor_dimensions_are_sensors_of_sge_a11() -> None:
    """Each chosen dimension goes to its own evaluator; the reward is their mean (A11)."""
    env = FrameSkipSensor(gym.make("CartPole-v1"), skip=6, read=ObservationSensor(indices=[0, 2]))
    wrapped = IntrinsicRewardWrapper(env, SGEReward(predictor="last", n_sensors=2))
    wrapped.reset(seed=0)
    _, _, _, _, info = wrapped.step(1)
    module = wrapped.module
    assert isinstance(module, SGEReward) and len(module.evaluators[0].sensors) == 2
    # the same rows through a MultiSensorEvaluator of its own give the same reward
    ev = MultiSensorEvaluator(2, method="proposed", predictor="last")
    R, _ = ev.evaluate_action(info["sensor"])
    assert info["intrinsic"] == pytest.approx(R)
    with pytest.raises(InputError, match=r"shape \(n_sensors=3"):
        bad = IntrinsicRewardWrapper(
            FrameSkipSensor(gym.make("CartPole-v1"), 4, read=ObservationSensor(indices=[0])),
            SGEReward(predictor="last", n_sensors=3),
        )
        bad.reset(seed=0)
        bad.step(0)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 200), accel=st.floats(0.0, 10.0))
def test_motion_pulse_mean_is_the_acceleration(n: int, accel: float) -> None:
    """Property: without noise the readings lie in [0, |a| pi/2] and their mean is
    |a| up to the midpoint rule's error (at most 0.6 / n**2 relative)."""
    env = MotionSensor(gym.make("sgeval/VibrationGrid-v0"), n_inputs=max(n, 3), noise=0.0)
    r = env.readings(accel)
    assert np.all(r >= 0.0) and np.all(r <= accel * np.pi / 2 + 1e-12)
    k = max(n, 3)
    assert accel - 1e-12 <= r.mean() <= accel * (1 + 0.6 / k**2) + 1e-12
