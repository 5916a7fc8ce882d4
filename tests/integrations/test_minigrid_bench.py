"""The MiniGrid benchmark's pieces: the noisy-TV tile, the metrics, one tiny unit."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from _integration_threads import one_torch_thread  # noqa: F401  (autouse fixture)

pytest.importorskip("minigrid")
pytest.importorskip("stable_baselines3")

from sgeval.errors import ConfigError
from sgeval.experiments.bench_minigrid import (
    MiniGridBenchConfig,
    NoisyTVTile,
    episode_metrics,
    run_minigrid_unit,
)

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def test_noisy_tv_tile_is_redrawn_every_step_while_in_view() -> None:
    env = NoisyTVTile(gym.make("MiniGrid-Empty-5x5-v0"), cell=(1, 2))
    plain = gym.make("MiniGrid-Empty-5x5-v0")
    obs, _ = env.reset(seed=0)
    ref, _ = plain.reset(seed=0)
    where = env.unwrapped.relative_coords(1, 2)
    assert where is not None  # the agent starts at (1, 1) facing right: (1, 2) is in view
    seen = {tuple(obs["image"][where])}
    for _ in range(6):
        obs, *_ = env.step(6)  # "done": a no-op, the agent stays put
        ref, *_ = plain.step(6)
        seen.add(tuple(obs["image"][where]))
        mask = np.ones(obs["image"].shape[:2], dtype=bool)
        mask[where] = False
        np.testing.assert_array_equal(obs["image"][mask], ref["image"][mask])  # only the tile
    assert len(seen) > 2


def test_episode_metrics_known_answers() -> None:
    ends = [(100, False), (200, False), (300, True), (400, True), (900, True)]
    out = episode_metrics(ends, frames=1000, threshold=0.6, window=3)
    assert out == {"success_rate": 1.0, "frames_to_threshold": 400.0, "episodes": 5.0}
    never = episode_metrics([(100, False)], frames=1000, threshold=0.5, window=5)
    assert never["frames_to_threshold"] == 1000.0 and never["success_rate"] == 0.0


def test_config_validation_names_the_field() -> None:
    with pytest.raises(ConfigError, match="arms"):
        MiniGridBenchConfig(arms=("sge",))
    with pytest.raises(ConfigError, match="frames"):
        MiniGridBenchConfig(frames=10)


@pytest.mark.parametrize("arm", ["count", "sge-proposed"])
def test_one_tiny_unit_runs(arm: str) -> None:
    cfg = MiniGridBenchConfig.smoke(frames=256, n_envs=2, n_steps=64)
    out = run_minigrid_unit("doorkey-tv", arm, 0, cfg)
    assert 0.0 <= out["success_rate"] <= 1.0
    assert 0 < out["frames_to_threshold"] <= 256
