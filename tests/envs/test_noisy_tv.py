"""NoisyTVGrid: calm, learnable and noisy-TV zones."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import sgeval.envs  # noqa: F401  (registers the ids)
from sgeval.envs import NoisyTVGrid
from sgeval.envs.layouts import (
    NOISY_TV_CHARS,
    NOISY_TV_DEFAULT,
    parse_layout,
    path_actions,
    shortest_path,
)
from sgeval.errors import ConfigError, InputError, LifecycleError

CheckEnv = Callable[..., None]
BOX_INF = r"A Box observation space (minimum|maximum) value is"
UP, RIGHT, DOWN, LEFT = 0, 1, 2, 3
TO_TV = [UP, RIGHT, UP, UP]  # S (6,1) -> (5,1) -> (5,2) -> door (4,2) -> TV (3,2)
TO_P = [DOWN, RIGHT, RIGHT, RIGHT]  # S (6,1) -> (7,1) -> (7,2) -> (7,3) -> p (7,4)
SMALL = ["#######", "#TSpmG#", "#sl####", "#######"]


def run(env: NoisyTVGrid, actions: list[int], seed: int | None = 0) -> list[tuple[Any, ...]]:
    obs, info = env.reset(seed=seed)
    out: list[tuple[Any, ...]] = [(obs, 0.0, False, False, info)]
    for action in actions:
        out.append(env.step(action))
        if out[-1][2] or out[-1][3]:
            break
    return out


def test_check_env_dict(check_env_clean: CheckEnv) -> None:
    check_env_clean(NoisyTVGrid(), allowed=[BOX_INF])


def test_check_env_cell_mode_and_custom(check_env_clean: CheckEnv) -> None:
    check_env_clean(NoisyTVGrid(obs_mode="cell"))
    check_env_clean(NoisyTVGrid(SMALL, n_inputs=4, n_tv_features=2), allowed=[BOX_INF])


def test_check_env_via_make(check_env_clean: CheckEnv) -> None:
    env = gym.make("sgeval/NoisyTVGrid-v0", layout=SMALL, obs_mode="cell")
    check_env_clean(env.unwrapped)


def test_spaces() -> None:
    env = NoisyTVGrid()
    assert env.action_space == gym.spaces.Discrete(4)
    space = env.observation_space
    assert isinstance(space, gym.spaces.Dict)
    assert space["cell"] == gym.spaces.Discrete(10 * 12)
    assert space["features"].shape == (10,) and space["features"].dtype == np.float32
    assert NoisyTVGrid(obs_mode="cell").observation_space == gym.spaces.Discrete(120)


def test_observation_features_off_and_on_the_tv() -> None:
    env = NoisyTVGrid()
    steps = run(env, TO_TV)
    obs, info = steps[0][0], steps[0][4]
    assert obs["cell"] == 6 * 12 + 1 and info["cell"] == (6, 1)
    np.testing.assert_allclose(obs["features"][:2], [6 / 10, 1 / 12], rtol=1e-6)
    assert np.all(obs["features"][2:] == 0) and info["at_tv"] is False
    assert [s[4]["zone"] for s in steps] == ["s", "s", "s", "s", "T"]
    tv_obs, tv_info = steps[-1][0], steps[-1][4]
    assert tv_info["at_tv"] is True and tv_info["cell"] == (3, 2)
    assert tv_obs["features"].dtype == np.float32
    assert np.all(tv_obs["features"][2:] != 0)
    # Staying on the TV (a wall hit) gives fresh, unpredictable features and sensors.
    again = env.step(LEFT)
    assert again[4]["cell"] == (3, 1) and again[4]["at_tv"]
    wall = env.step(LEFT)
    assert wall[4]["wall_hit"] and wall[4]["at_tv"]
    assert not np.allclose(wall[0]["features"][2:], again[0]["features"][2:])


def test_tv_sensor_is_large_iid_and_seed_dependent() -> None:
    one = run(NoisyTVGrid(), TO_TV, seed=1)[-1][4]["sensor"]
    two = run(NoisyTVGrid(), TO_TV, seed=1)[-1][4]["sensor"]
    other = run(NoisyTVGrid(), TO_TV, seed=2)[-1][4]["sensor"]
    np.testing.assert_array_equal(one, two)
    assert not np.array_equal(one, other)
    assert one.shape == (100,) and one.dtype == np.float64
    assert np.all(np.abs(one) <= 9.5) and np.max(np.abs(one)) > 8.0
    # Always i.i.d., even with signal="per_action" (which only shapes s/m/l cells).
    wave = run(NoisyTVGrid(signal="per_action"), TO_TV)[-1][4]["sensor"]
    sine = np.sin(2 * np.pi * np.arange(1, 101) / 25)
    keep = np.abs(sine) > 0.1
    assert np.ptp(wave[keep] / sine[keep]) > 1.0  # not one U times the sine


def test_learnable_zone_is_a_deterministic_sine_cell_phase() -> None:
    steps = run(NoisyTVGrid(), TO_P, seed=0)
    info = steps[-1][4]
    assert info["zone"] == "p" and info["cell"] == (7, 4)
    n = np.arange(1, 101)
    expected = 2.5 * np.sin(2 * np.pi * (7 * 12 + 4 + n) / 40)
    np.testing.assert_allclose(info["sensor"], expected, atol=1e-12)
    # Same waveform whatever the seed.
    other = run(NoisyTVGrid(), TO_P, seed=99)[-1][4]["sensor"]
    np.testing.assert_array_equal(info["sensor"], other)


def test_learnable_zone_clock_phase_and_period() -> None:
    env = NoisyTVGrid(learnable_phase="clock", learnable_period=30)
    sensor = run(env, TO_P)[-1][4]["sensor"]
    n = np.arange(1, 101)
    # Reset and three actions emitted 400 inputs before this action.
    np.testing.assert_allclose(sensor, 2.5 * np.sin(2 * np.pi * (400 + n) / 30), atol=1e-12)
    # One more action in the hall continues the clock.
    nxt = env.step(RIGHT)[4]["sensor"]
    np.testing.assert_allclose(nxt, 2.5 * np.sin(2 * np.pi * (500 + n) / 30), atol=1e-12)


def test_calm_zone_sensor_bounds() -> None:
    for _, _, _, _, info in run(NoisyTVGrid(), [DOWN, RIGHT, UP]):
        assert info["zone"] == "s"
        assert np.all(np.abs(info["sensor"]) <= 0.5) and np.max(np.abs(info["sensor"])) > 0.4


def test_shortest_path_reaches_goal_with_goal_reward() -> None:
    actions = path_actions(shortest_path(parse_layout(NOISY_TV_DEFAULT, allowed=NOISY_TV_CHARS)))
    steps = run(NoisyTVGrid(), actions)
    assert len(actions) == 15 and len(steps) == 16
    assert [s[1] for s in steps[1:]] == [-1.0] * 14 + [2.0]
    assert steps[-1][2] is True and steps[-1][3] is False
    assert not any(s[4]["at_tv"] for s in steps)


def test_wall_hit_and_truncation() -> None:
    env = NoisyTVGrid(max_steps=3)
    steps = run(env, [LEFT, LEFT, LEFT, LEFT])
    assert [s[1] for s in steps[1:]] == [-10.0] * 3
    assert all(s[4]["cell"] == (6, 1) for s in steps)
    assert [s[3] for s in steps[1:]] == [False, False, True]
    with pytest.raises(LifecycleError):
        env.step(LEFT)


def test_same_seed_same_trajectory_both_obs_modes() -> None:
    rng = np.random.default_rng(1)
    actions = TO_TV + [int(a) for a in rng.integers(0, 4, size=40)]
    one = run(NoisyTVGrid(), actions, seed=3)
    two = run(NoisyTVGrid(), actions, seed=3)
    flat = run(NoisyTVGrid(obs_mode="cell"), actions, seed=3)
    for a, b, c in zip(one, two, flat, strict=True):
        assert a[0]["cell"] == b[0]["cell"] == c[0]
        np.testing.assert_array_equal(a[0]["features"], b[0]["features"])
        assert a[1:4] == b[1:4] == c[1:4]
        np.testing.assert_array_equal(a[4]["sensor"], b[4]["sensor"])
        np.testing.assert_array_equal(a[4]["sensor"], c[4]["sensor"])
    assert isinstance(flat[0][0], np.int64)


# ------------------------------ each argument changes behaviour ------------------------


def test_tv_feature_arguments() -> None:
    assert run(NoisyTVGrid(n_tv_features=0), TO_TV)[-1][0]["features"].shape == (2,)
    assert run(NoisyTVGrid(n_tv_features=3), TO_TV)[-1][0]["features"].shape == (5,)
    silent = run(NoisyTVGrid(tv_feature_scale=0.0), TO_TV)[-1][0]["features"]
    assert np.all(silent[2:] == 0)
    base = run(NoisyTVGrid(), TO_TV)[-1][0]["features"]
    big = run(NoisyTVGrid(tv_feature_scale=3.0), TO_TV)[-1][0]["features"]
    np.testing.assert_allclose(big[2:], 3.0 * base[2:], rtol=1e-6)


def test_amplitudes_and_n_inputs() -> None:
    tv = run(NoisyTVGrid(amplitudes={"T": 0.1}), TO_TV)[-1][4]["sensor"]
    assert np.all(np.abs(tv) <= 0.1)
    p = run(NoisyTVGrid(amplitudes={"p": 1.0}), TO_P)[-1][4]["sensor"]
    assert np.max(np.abs(p)) == pytest.approx(1.0, abs=1e-3)
    assert run(NoisyTVGrid(n_inputs=6), [])[0][4]["sensor"].shape == (6,)


def test_rewards_reward_mode_signal_period() -> None:
    assert run(NoisyTVGrid(wall_reward=-2.0), [LEFT])[1][1] == -2.0
    assert run(NoisyTVGrid(step_reward=-0.1), [UP])[1][1] == -0.1
    assert run(NoisyTVGrid(reward_mode="add"), [LEFT])[1][1] == -11.0
    small_goal = run(NoisyTVGrid(SMALL, goal_reward=5.0), [RIGHT, RIGHT, RIGHT])
    assert [s[1] for s in small_goal[1:]] == [-1.0, -1.0, 5.0]
    w25 = run(NoisyTVGrid(signal="per_action"), [UP])[1][4]["sensor"]
    w10 = run(NoisyTVGrid(signal="per_action", period=10), [UP])[1][4]["sensor"]
    n = np.arange(1, 101)
    np.testing.assert_allclose(w25, w25[0] / np.sin(2 * np.pi / 25) * np.sin(2 * np.pi * n / 25))
    assert not np.allclose(w25, w10)


def test_render_ansi() -> None:
    env = NoisyTVGrid(SMALL, render_mode="ansi")
    env.reset(seed=0)
    env.step(RIGHT)
    assert env.render() == "\n".join(["#######", "#TSAmG#", "#sl####", "#######"])


# ---------------------------------------- errors ----------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"layout": ["#####", "#SxG#", "#####"]}, r"unknown character 'x' at row 1, column 2"),
        ({"layout": ["#####", "#S#G#", "#####"]}, r"cannot be reached"),
        ({"goal_reward": float("inf")}, r"goal_reward must be finite"),
        ({"reward_mode": "mul"}, r"reward_mode must be one of"),
        ({"max_steps": 0}, r"max_steps must be >= 1"),
        ({"n_inputs": 0}, r"n_inputs must be >= 1"),
        ({"amplitudes": {"q": 1}}, r"amplitudes has an unknown key 'q'"),
        ({"signal": "tv"}, r"signal must be one of"),
        ({"period": 0.0}, r"period must be > 0"),
        ({"learnable_period": 0}, r"learnable_period must be > 0"),
        ({"learnable_phase": "step"}, r"learnable_phase must be one of"),
        ({"n_tv_features": -1}, r"n_tv_features must be >= 0"),
        ({"n_tv_features": 2.0}, r"n_tv_features must be an integer"),
        ({"tv_feature_scale": -1.0}, r"tv_feature_scale must be >= 0"),
        ({"obs_mode": "flat"}, r"obs_mode must be one of"),
        ({"render_mode": "human"}, r"render_mode must be one of"),
    ],
)
def test_bad_arguments(kwargs: dict[str, Any], pattern: str) -> None:
    with pytest.raises(ConfigError, match=pattern):
        NoisyTVGrid(**kwargs)


def test_lifecycle_actions_options() -> None:
    env = NoisyTVGrid()
    with pytest.raises(LifecycleError, match="before reset"):
        env.step(UP)
    with pytest.raises(ConfigError, match=r"options has an unknown key 'trial'"):
        env.reset(options={"trial": 2})
    env.reset(seed=0)
    with pytest.raises(InputError, match="action"):
        env.step(5)
