"""VibrationGrid (paper Section 4.2)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sgeval.envs  # noqa: F401  (registers the ids)
from sgeval.envs import VibrationGrid
from sgeval.envs.layouts import (
    GRID_LAYOUT_A,
    GRID_LAYOUT_B,
    LayoutError,
    parse_layout,
    path_actions,
    shortest_path,
)
from sgeval.errors import ConfigError, InputError, LifecycleError

CheckEnv = Callable[..., None]
UP, RIGHT, DOWN, LEFT = 0, 1, 2, 3

# S at (1,1), G at (1,4); small/medium/large all present.
SMALL = ["######", "#SmlG#", "#sss##", "######"]
SMALL_2 = ["######", "#S##G#", "#smls#", "######"]


def run(env: VibrationGrid, actions: list[int], seed: int | None = 0) -> list[tuple[Any, ...]]:
    obs, info = env.reset(seed=seed)
    out: list[tuple[Any, ...]] = [(obs, 0.0, False, False, info)]
    for action in actions:
        out.append(env.step(action))
        if out[-1][2] or out[-1][3]:
            break
    return out


def test_check_env_default(check_env_clean: CheckEnv) -> None:
    check_env_clean(VibrationGrid())


def test_check_env_custom(check_env_clean: CheckEnv) -> None:
    check_env_clean(VibrationGrid([SMALL, SMALL_2], switch_after=1, n_inputs=5))


def test_check_env_via_make(check_env_clean: CheckEnv) -> None:
    env = gym.make("sgeval/VibrationGrid-v0", layouts=[SMALL], max_steps=10)
    grid = env.unwrapped
    assert isinstance(grid, VibrationGrid)
    check_env_clean(grid)
    env.reset(seed=0)
    assert grid.trial == 1
    env.reset()
    assert grid.trial == 2


def test_spaces() -> None:
    env = VibrationGrid()
    assert env.action_space == gym.spaces.Discrete(4)
    assert env.observation_space == gym.spaces.Discrete(12 * 13)
    assert [lay.name for lay in env.layouts] == ["a", "b"]


def test_shortest_path_in_a_reaches_goal() -> None:
    env = VibrationGrid()
    actions = path_actions(shortest_path(parse_layout(GRID_LAYOUT_A)))
    assert len(actions) == 19
    steps = run(env, actions)
    assert len(steps) == 20
    assert [s[2] for s in steps[1:]] == [False] * 18 + [True]
    assert not any(s[3] for s in steps)
    assert [s[1] for s in steps[1:]] == [-1.0] * 18 + [2.0]
    last = steps[-1]
    assert last[0] == 10 * 13 + 11 and last[4]["cell"] == (10, 11)
    zones = "".join(s[4]["vibration"] for s in steps)
    assert zones == "s" * 3 + "m" * 14 + "s" * 3
    assert all(not s[4]["wall_hit"] for s in steps)


def test_wall_hit_keeps_position_and_gives_wall_reward() -> None:
    env = VibrationGrid()
    obs0, _ = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(UP)
    assert obs == obs0 and info["cell"] == (1, 1)
    assert reward == -10.0 and info["wall_hit"] is True
    assert not terminated and not truncated
    # The sensor is the previous cell's: S is small vibration.
    assert info["vibration"] == "s" and np.all(np.abs(info["sensor"]) <= 0.5)
    # Into an inner wall too (row 2, column 4 is a wall).
    for _ in range(3):
        env.step(RIGHT)
    obs, reward, _, _, info = env.step(DOWN)
    assert info["cell"] == (1, 4) and reward == -10.0 and info["vibration"] == "m"


def test_truncation_at_max_steps() -> None:
    env = VibrationGrid(max_steps=5)
    steps = run(env, [UP] * 10)
    assert len(steps) == 6
    assert [s[3] for s in steps[1:]] == [False] * 4 + [True]
    assert not any(s[2] for s in steps)
    with pytest.raises(LifecycleError):
        env.step(UP)


def test_goal_on_last_allowed_step_terminates_not_truncates() -> None:
    env = VibrationGrid([SMALL], max_steps=3)
    steps = run(env, [RIGHT, RIGHT, RIGHT])
    assert steps[-1][2] is True and steps[-1][3] is False


def test_sensor_shape_dtype_and_amplitude_bounds() -> None:
    env = VibrationGrid([SMALL])
    for _, _, _, _, info in run(env, [DOWN, RIGHT, UP, RIGHT, RIGHT]):
        sensor = info["sensor"]
        amp = {"s": 0.5, "m": 2.5, "l": 9.5}[info["vibration"]]
        assert sensor.shape == (100,) and sensor.dtype == np.float64
        assert np.all(np.abs(sensor) <= amp) and np.max(np.abs(sensor)) > 0.8 * amp
    zones = [s[4]["vibration"] for s in run(env, [RIGHT, RIGHT, RIGHT])]
    assert zones == ["s", "m", "l", "s"]


def test_same_seed_same_trajectory_different_seed_differs() -> None:
    rng = np.random.default_rng(0)
    actions = [int(a) for a in rng.integers(0, 4, size=60)]
    one = run(VibrationGrid(), actions, seed=7)
    two = run(VibrationGrid(), actions, seed=7)
    other = run(VibrationGrid(), actions, seed=8)
    assert len(one) == len(two)
    for a, b in zip(one, two, strict=True):
        assert a[:4] == b[:4]
        np.testing.assert_array_equal(a[4]["sensor"], b[4]["sensor"])
    assert not np.array_equal(one[1][4]["sensor"], other[1][4]["sensor"])


@settings(max_examples=25, deadline=None)
@given(
    actions=st.lists(st.integers(0, 3), min_size=1, max_size=120),
    layout_index=st.integers(0, 1),
    seed=st.integers(0, 1000),
)
def test_random_walks_property(actions: list[int], layout_index: int, seed: int) -> None:
    env = VibrationGrid(switch_after=1, n_inputs=8, max_steps=100)
    obs, info = env.reset(seed=seed, options={"trial": 1 + layout_index})
    lay = env.layout
    assert lay.rows == (GRID_LAYOUT_A, GRID_LAYOUT_B)[layout_index]
    for n, action in enumerate(actions, start=1):
        prev = info["cell"]
        obs, reward, terminated, truncated, info = env.step(action)
        cell = info["cell"]
        assert obs in env.observation_space and obs == lay.index(cell)
        assert not lay.is_wall(cell)
        assert info["wall_hit"] == (cell == prev)
        expected = -10.0 if info["wall_hit"] else 2.0 if cell == lay.goal else -1.0
        assert reward == expected
        assert terminated == (cell == lay.goal)
        assert truncated == (not terminated and n == 100)
        amp = {"s": 0.5, "m": 2.5, "l": 9.5}[info["vibration"]]
        assert np.all(np.abs(info["sensor"]) <= amp)
        if terminated or truncated:
            break


# ---------------------------------- trials and switching -------------------------------


def test_switch_to_layout_b_after_switch_after_trials() -> None:
    env = VibrationGrid(switch_after=2)
    seen = []
    for k in range(5):
        _, info = env.reset(seed=0) if k == 0 else env.reset()
        seen.append((info["trial"], info["layout_index"], env.trial))
    assert seen == [(1, 0, 1), (2, 0, 2), (3, 1, 3), (4, 1, 4), (5, 1, 5)]
    # In b, a's route is closed at row 4, column 11: walking it hits the wall there.
    a_actions = path_actions(shortest_path(parse_layout(GRID_LAYOUT_A)))
    env.reset(options={"trial": 3})
    hits = [env.step(a)[4] for a in a_actions[:13]]
    assert hits[-1]["wall_hit"] and hits[-1]["cell"] == (3, 11)
    # And b's own 19-action route reaches the goal.
    env.reset()
    b_actions = path_actions(shortest_path(parse_layout(GRID_LAYOUT_B)))
    results = [env.step(a) for a in b_actions]
    assert len(b_actions) == 19 and results[-1][2] is True


def test_layout_switch_generalises_and_clamps() -> None:
    env = VibrationGrid([SMALL, SMALL_2, SMALL], switch_after=3)
    assert [env.layout_for_trial(k) for k in (1, 3, 4, 6, 7, 100)] == [0, 0, 1, 1, 2, 2]
    env.reset(seed=0, options={"trial": 4})
    assert env.layout.rows == tuple(SMALL_2) and env.layout_index == 1


def test_reset_options_and_seeded_reset() -> None:
    env = VibrationGrid(switch_after=400)
    _, info = env.reset(seed=1, options={"trial": 401})
    assert info["trial"] == 401 and info["layout_index"] == 1
    _, info = env.reset()
    assert info["trial"] == 402
    _, info = env.reset(options={"trial": 400})
    assert info["layout_index"] == 0
    # A seeded reset starts a new experiment at trial 1.
    _, info = env.reset(seed=1)
    assert info["trial"] == 1 and info["layout_index"] == 0
    _, info = env.reset(options={})
    assert info["trial"] == 2


def test_trial_readable_through_make() -> None:
    env = gym.make("sgeval/VibrationGrid-v0", switch_after=1)
    grid = env.unwrapped
    assert isinstance(grid, VibrationGrid)
    assert grid.trial == 0
    env.reset(seed=0)
    _, info = env.reset()
    assert grid.trial == 2 and info["layout_index"] == 1


# ------------------------------ each argument changes behaviour ------------------------


def test_rewards_change() -> None:
    assert run(VibrationGrid([SMALL], step_reward=-0.25), [RIGHT])[1][1] == -0.25
    assert run(VibrationGrid([SMALL], wall_reward=-3.0), [UP])[1][1] == -3.0
    goal = run(VibrationGrid([SMALL], goal_reward=7.0), [RIGHT, RIGHT, RIGHT])
    assert [s[1] for s in goal[1:]] == [-1.0, -1.0, 7.0]


def test_reward_mode_add() -> None:
    env = VibrationGrid([SMALL], reward_mode="add")
    assert [s[1] for s in run(env, [UP, RIGHT, RIGHT, RIGHT])[1:]] == [-11.0, -1.0, -1.0, 1.0]


def test_n_inputs_amplitudes_signal_period_change() -> None:
    assert run(VibrationGrid([SMALL], n_inputs=3), [])[0][4]["sensor"].shape == (3,)
    loud = run(VibrationGrid([SMALL], amplitudes={"m": 50.0}), [RIGHT])[1][4]["sensor"]
    assert np.max(np.abs(loud)) > 2.5
    wave = run(VibrationGrid([SMALL], signal="per_action"), [RIGHT])[1][4]["sensor"]
    n = np.arange(1, 101)
    np.testing.assert_allclose(wave, wave[0] / np.sin(2 * np.pi / 25) * np.sin(2 * np.pi * n / 25))
    wave10 = run(VibrationGrid([SMALL], signal="per_action", period=10), [RIGHT])[1][4]["sensor"]
    assert not np.allclose(wave, wave10)


def test_switch_after_changes() -> None:
    env1 = VibrationGrid(switch_after=1)
    env3 = VibrationGrid(switch_after=3)
    for env in (env1, env3):
        env.reset(seed=0)
        env.reset()
    assert (env1.layout_index, env3.layout_index) == (1, 0)


def test_render_ansi() -> None:
    env = VibrationGrid([SMALL], render_mode="ansi")
    env.reset(seed=0)
    env.step(RIGHT)
    assert env.render() == "\n".join(["######", "#SAlG#", "#sss##", "######"])


# ---------------------------------------- errors ----------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"layouts": [SMALL, ["#####", "#SmG#", "#####"]]}, r"layouts\[1\].*shape \(3, 5\)"),
        ({"layouts": SMALL}, r"layouts looks like a single layout"),
        ({"layouts": []}, r"layouts must hold at least one layout"),
        ({"layouts": 5}, r"layouts must be a list of layouts"),
        ({"layouts": "\n".join(SMALL)}, r"layouts must be a list of layouts"),
        ({"layouts": [SMALL, ["#####", "#SxG#", "#####"]]}, r"layouts\[1\].*row 1, column 2"),
        (
            {"layouts": [["######", "#STsG#", "######"]]},
            r"unknown character 'T' at row 1, column 2",
        ),
        ({"switch_after": 0}, r"switch_after must be >= 1"),
        ({"switch_after": 1.5}, r"switch_after must be an integer"),
        ({"goal_reward": float("nan")}, r"goal_reward must be finite"),
        ({"step_reward": "x"}, r"step_reward must be a real number"),
        ({"wall_reward": None}, r"wall_reward must be a real number"),
        ({"reward_mode": "sum"}, r"reward_mode must be one of"),
        ({"max_steps": 0}, r"max_steps must be >= 1"),
        ({"n_inputs": -1}, r"n_inputs must be >= 1"),
        ({"amplitudes": {"T": 1.0}}, r"amplitudes has an unknown key 'T'"),
        ({"signal": "iid2"}, r"signal must be one of"),
        ({"period": -2}, r"period must be > 0"),
        ({"render_mode": "human"}, r"render_mode must be one of"),
    ],
)
def test_bad_arguments(kwargs: dict[str, Any], pattern: str) -> None:
    with pytest.raises(ConfigError, match=pattern):
        VibrationGrid(**kwargs)


def test_layout_objects_keep_their_name_in_errors() -> None:
    a = parse_layout(GRID_LAYOUT_A, name="mine")
    with pytest.raises(ConfigError, match=r"layouts\[1\] \('mine'\) has shape \(12, 13\)"):
        VibrationGrid([SMALL, a])
    with pytest.raises(LayoutError, match="layouts\\[0\\]"):
        VibrationGrid([["#S#G#"]])


def test_bad_reset_options_and_actions() -> None:
    env = VibrationGrid([SMALL])
    with pytest.raises(LifecycleError, match="before reset"):
        env.step(0)
    with pytest.raises(ConfigError, match=r"options\['trial'\] must be >= 1"):
        env.reset(options={"trial": 0})
    with pytest.raises(ConfigError, match=r"options has an unknown key 'layout'"):
        env.reset(options={"layout": 1})
    with pytest.raises(ConfigError, match=r"options must be a mapping"):
        env.reset(options=[1])  # type: ignore[arg-type]
    env.reset(seed=0)
    for bad in (4, -1, 1.0, "up"):
        with pytest.raises(InputError, match="action"):
            env.step(bad)
