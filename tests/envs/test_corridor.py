"""VibrationCorridor (paper Section 4.1)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import sgeval.envs  # noqa: F401  (registers the ids)
from sgeval.envs import VibrationCorridor
from sgeval.envs.layouts import CORRIDOR_DEFAULT, LayoutError, parse_layout
from sgeval.errors import ConfigError, InputError, LifecycleError

CheckEnv = Callable[..., None]


def walk(env: VibrationCorridor, seed: int = 0) -> list[tuple[Any, ...]]:
    """Run one episode; returns (obs, reward, terminated, truncated, info) per step."""
    obs, info = env.reset(seed=seed)
    out: list[tuple[Any, ...]] = [(obs, 0.0, False, False, info)]
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(0)
        out.append((obs, reward, terminated, truncated, info))
        done = terminated or truncated
    return out


def test_check_env_default(check_env_clean: CheckEnv) -> None:
    check_env_clean(VibrationCorridor())


def test_check_env_custom(check_env_clean: CheckEnv) -> None:
    check_env_clean(VibrationCorridor("SsmlG", n_inputs=7))


def test_check_env_via_make(check_env_clean: CheckEnv) -> None:
    env = gym.make("sgeval/VibrationCorridor-v0", layout="SsssmmmllG")
    corridor = env.unwrapped
    assert isinstance(corridor, VibrationCorridor)
    check_env_clean(corridor)
    assert corridor.layout.width == 10


def test_spaces_and_default_run() -> None:
    env = VibrationCorridor()
    assert env.action_space == gym.spaces.Discrete(1)
    assert env.observation_space == gym.spaces.Discrete(len(CORRIDOR_DEFAULT))
    assert env.max_steps == len(CORRIDOR_DEFAULT) - 1 == 45
    steps = walk(env)
    assert len(steps) == 46
    obs = [s[0] for s in steps]
    assert obs == list(range(46)) and all(isinstance(o, np.int64) for o in obs)
    assert all(s[1] == 0.0 for s in steps)
    assert [s[2] for s in steps[1:]] == [False] * 44 + [True]
    assert not any(s[3] for s in steps)
    zones = "".join(s[4]["vibration"] for s in steps)
    assert zones == "s" * 15 + "m" * 15 + "l" * 15 + "s"
    assert [s[4]["cell"] for s in steps[:3]] == [(0, 0), (0, 1), (0, 2)]
    assert [s[4]["steps"] for s in steps[:3]] == [0, 1, 2]


def test_sensor_shape_dtype_and_amplitude_bounds() -> None:
    env = VibrationCorridor()
    for _, _, _, _, info in walk(env, seed=5):
        sensor = info["sensor"]
        amp = {"s": 0.5, "m": 2.5, "l": 9.5}[info["vibration"]]
        assert sensor.shape == (100,) and sensor.dtype == np.float64
        assert np.all(np.abs(sensor) <= amp)
        assert np.max(np.abs(sensor)) > 0.8 * amp  # 100 uniform draws fill the range


def test_same_seed_same_run_different_seed_differs() -> None:
    one = walk(VibrationCorridor(), seed=11)
    two = walk(VibrationCorridor(), seed=11)
    other = walk(VibrationCorridor(), seed=12)
    for a, b in zip(one, two, strict=True):
        assert a[:4] == b[:4]
        np.testing.assert_array_equal(a[4]["sensor"], b[4]["sensor"])
    assert not np.array_equal(one[3][4]["sensor"], other[3][4]["sensor"])


def test_layout_forms() -> None:
    assert VibrationCorridor(["SmG"]).layout.rows == ("SmG",)
    assert VibrationCorridor(parse_layout(["SlG"])).layout.rows == ("SlG",)
    # Cells right of G or left of S are allowed (never visited).
    env = VibrationCorridor("#SmGs")
    steps = walk(env)
    assert [s[0] for s in steps] == [1, 2, 3]


# --------------------------- each argument changes behaviour ---------------------------


def test_n_inputs() -> None:
    _, info = VibrationCorridor(n_inputs=7).reset(seed=0)
    assert info["sensor"].shape == (7,)


def test_amplitudes() -> None:
    env = VibrationCorridor("SmG", amplitudes={"m": 100.0})
    env.reset(seed=0)
    _, _, _, _, info = env.step(0)
    assert np.max(np.abs(info["sensor"])) > 2.5 and np.all(np.abs(info["sensor"]) <= 100.0)


def test_signal_and_period() -> None:
    env = VibrationCorridor("SmG", signal="per_action", period=10)
    env.reset(seed=0)
    sensor = env.step(0)[4]["sensor"]
    n = np.arange(1, 101)
    ratio = sensor / np.sin(2 * np.pi * n / 10)
    finite = np.abs(np.sin(2 * np.pi * n / 10)) > 1e-6
    assert np.ptp(ratio[finite]) < 1e-9  # one U for the whole action
    env20 = VibrationCorridor("SmG", signal="per_action", period=20)
    env20.reset(seed=0)
    assert not np.allclose(env20.step(0)[4]["sensor"], sensor)


def test_max_steps_truncates() -> None:
    steps = walk(VibrationCorridor(max_steps=3))
    assert len(steps) == 4
    assert steps[-1][3] is True and steps[-1][2] is False
    assert steps[-1][4]["cell"] == (0, 3)


def test_step_reward() -> None:
    steps = walk(VibrationCorridor("SsG", step_reward=-0.5))
    assert [s[1] for s in steps[1:]] == [-0.5, -0.5]


def test_render_mode() -> None:
    env = VibrationCorridor("SsmG", render_mode="ansi")
    env.reset(seed=0)
    env.step(0)
    assert env.render() == "SAmG"
    assert VibrationCorridor("SsmG").render() is None


# --------------------------------- errors and lifecycle --------------------------------


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"layout": ["SsG", "sss"]}, r"layout must have exactly one row, got 2"),
        ({"layout": "GssS"}, r"start \(column 3\) must lie left of the goal \(column 0\)"),
        ({"layout": "SsxG"}, r"unknown character 'x' at row 0, column 2"),
        ({"layout": "SsTG"}, r"unknown character 'T' at row 0, column 2"),
        ({"n_inputs": 0}, r"n_inputs must be >= 1"),
        ({"n_inputs": 2.5}, r"n_inputs must be an integer"),
        ({"n_inputs": True}, r"n_inputs must be an integer"),
        ({"amplitudes": {"s": -1}}, r"amplitudes\['s'\]"),
        ({"signal": "white"}, r"signal must be one of"),
        ({"period": 0}, r"period must be > 0"),
        ({"max_steps": 0}, r"max_steps must be >= 1"),
        ({"step_reward": float("inf")}, r"step_reward must be finite"),
        ({"render_mode": "human"}, r"render_mode must be one of"),
    ],
)
def test_bad_arguments(kwargs: dict[str, Any], pattern: str) -> None:
    with pytest.raises(ConfigError, match=pattern):
        VibrationCorridor(**kwargs)


def test_layout_errors_are_layout_errors() -> None:
    with pytest.raises(LayoutError):
        VibrationCorridor("SsmG\nSsmG")


def test_lifecycle_and_actions() -> None:
    env = VibrationCorridor("SsG")
    with pytest.raises(LifecycleError, match="before reset"):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(InputError, match="action"):
        env.step(1)
    with pytest.raises(InputError, match="action"):
        env.step(True)
    env.step(np.int64(0))
    env.step(0)
    with pytest.raises(LifecycleError, match="after the episode ended"):
        env.step(0)
    with pytest.raises(ConfigError, match="options has an unknown key 'trial'"):
        env.reset(options={"trial": 3})
