"""render_mode="rgb_array" on every sgeval env, and RecordVideo writing a video of one."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import sgeval.envs
from sgeval.envs._base import AGENT_COLOUR, CELL_PIXELS

ENV_IDS = sorted(sgeval.envs.ENV_IDS)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_rgb_array_is_a_uint8_picture_with_the_agent(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    layout = env.unwrapped.layout
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
    assert frame.shape == (layout.height * CELL_PIXELS, layout.width * CELL_PIXELS, 3)
    r, c = env.unwrapped.cell
    centre = frame[r * CELL_PIXELS + CELL_PIXELS // 2, c * CELL_PIXELS + CELL_PIXELS // 2]
    assert tuple(int(v) for v in centre) == AGENT_COLOUR
    # the agent is drawn in its cell only
    agent_px = np.all(frame == np.array(AGENT_COLOUR, dtype=np.uint8), axis=-1)
    rows, cols = np.nonzero(agent_px)
    assert rows.min() // CELL_PIXELS == rows.max() // CELL_PIXELS == r
    assert cols.min() // CELL_PIXELS == cols.max() // CELL_PIXELS == c
    # after a step that moves, the picture changes with the agent
    env.step(0 if env.action_space.n == 1 else 1)  # right (the corridor's only action)
    if env.unwrapped.cell != (r, c):
        assert not np.array_equal(env.render(), frame)


def test_walls_and_zones_have_their_colours() -> None:
    from sgeval.envs._base import CELL_COLOURS

    env = gym.make("sgeval/NoisyTVGrid-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    chars = env.unwrapped.layout.chars
    for ch in {str(x) for x in chars.ravel()}:
        r, c = (int(v) for v in np.argwhere(chars == ch)[0])
        if (r, c) == env.unwrapped.cell:
            continue
        px = frame[r * CELL_PIXELS + 2, c * CELL_PIXELS + 2]
        assert tuple(int(v) for v in px) == CELL_COLOURS[ch], ch


def test_ansi_is_kept() -> None:
    env = gym.make("sgeval/VibrationCorridor-v0", layout="SsmG", render_mode="ansi")
    env.reset(seed=0)
    assert env.render() == "AsmG"


def test_record_video_writes_a_video(tmp_path: Path) -> None:
    pytest.importorskip("moviepy")
    env = gym.make("sgeval/VibrationGrid-v0", render_mode="rgb_array", max_steps=12)
    folder = tmp_path / "videos"
    env = gym.wrappers.RecordVideo(
        env, str(folder), episode_trigger=lambda ep: ep == 0, disable_logger=True
    )
    env.reset(seed=0)
    done = False
    while not done:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        done = term or trunc
    env.close()
    videos = list(folder.glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000


def test_sb3_vec_video_recorder_writes_a_video(tmp_path: Path) -> None:
    pytest.importorskip("moviepy")
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecVideoRecorder

    venv = make_vec_env("sgeval/VibrationGrid-v0", n_envs=2, seed=0, env_kwargs={"n_inputs": 5})
    folder = tmp_path / "vec"
    venv = VecVideoRecorder(
        venv, str(folder), record_video_trigger=lambda step: step == 0, video_length=8
    )
    venv.reset()
    for _ in range(10):
        venv.step(np.array([venv.action_space.sample() for _ in range(2)]))
    venv.close()
    videos = list(folder.glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000
