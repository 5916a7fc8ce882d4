"""RNDReward: learning, normalisations and the effect of every constructor argument."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces

from sgeval.errors import ConfigError
from sgeval.rewards import RNDReward, TransitionBatch

K = 8


def visit_batch(states: np.ndarray) -> TransitionBatch:
    s = np.asarray(states)
    return TransitionBatch(obs=s[:, None], actions=np.zeros((len(s), 1), int), next_obs=s[:, None])


def test_error_falls_on_visited_states_and_stays_high_elsewhere() -> None:
    m = RNDReward(spaces.Discrete(K), normalize=False)
    m.reset(0)
    seen, unseen = visit_batch(np.arange(4)), visit_batch(np.arange(4, K))
    first = m.compute(seen).mean()
    for _ in range(150):
        m.update(seen)
    assert m.compute(seen).mean() < 0.05 * first
    # states never trained on remain novel
    assert m.compute(unseen).mean() > 10 * m.compute(seen).mean()


def test_obs_normalisation_is_whitened_and_clipped() -> None:
    m = RNDReward(spaces.Box(-100, 100, (2,)), obs_clip=5.0)
    m.reset(0)
    rng = np.random.default_rng(0)
    data = rng.normal(loc=[10.0, -3.0], scale=[2.0, 0.5], size=(400, 1, 2))
    m.update(TransitionBatch(data, np.zeros((400, 1)), data))
    x = m._inputs(data[:, 0])
    np.testing.assert_allclose(x.mean(0), 0.0, atol=1e-3)
    np.testing.assert_allclose(x.std(0), 1.0, atol=1e-2)
    far = m._inputs(np.array([[1e3, 1e3]]))
    np.testing.assert_array_equal(far, [[5.0, 5.0]])


def test_compute_reads_obs_stats_update_moves_them() -> None:
    m = RNDReward(spaces.Box(-10, 10, (2,)))
    m.reset(0)
    b = TransitionBatch(np.ones((3, 1, 2)), np.zeros((3, 1)), np.ones((3, 1, 2)))
    m.compute(b)
    np.testing.assert_array_equal(m._obs_mean, 0.0)
    m.update(b)
    np.testing.assert_allclose(m._obs_mean, 1.0, rtol=1e-3)


def test_reward_normalisation_on_by_default() -> None:
    assert RNDReward(spaces.Discrete(K)).normalize is True


BASE = {
    "feature_dim": 32,
    "hidden_dim": 64,
    "lr": 1e-3,
    "n_epochs": 1,
    "normalize_obs": True,
    "obs_clip": 5.0,
    "normalize": False,
}


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("feature_dim", 8),
        ("hidden_dim", 16),
        ("lr", 1e-2),
        ("n_epochs", 3),
        ("normalize_obs", False),
        ("obs_clip", 0.5),
    ],
)
def test_each_argument_changes_behaviour(field: str, value: object) -> None:
    rng = np.random.default_rng(0)
    data = rng.normal(scale=3.0, size=(20, 1, 2))
    batch = TransitionBatch(data, np.zeros((20, 1)), data)
    a = RNDReward(spaces.Box(-10, 10, (2,)), **BASE)  # type: ignore[arg-type]
    b = RNDReward(spaces.Box(-10, 10, (2,)), **{**BASE, field: value})  # type: ignore[arg-type]
    a.reset(0)
    b.reset(0)
    for m in (a, b):
        for _ in range(3):
            m.update(batch)
    assert not np.allclose(a.compute(batch), b.compute(batch))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"feature_dim": 0}, "feature_dim"),
        ({"hidden_dim": "64"}, "hidden_dim"),
        ({"lr": 0.0}, "lr"),
        ({"n_epochs": -1}, "n_epochs"),
        ({"normalize_obs": "yes"}, "normalize_obs"),
        ({"obs_clip": 0.0}, "obs_clip"),
        ({"observation_space": 5}, "observation_space"),
        ({"obs_encoder": np.asarray}, "encoded_dim"),
    ],
)
def test_config_errors_name_the_field(kwargs: dict[str, object], field: str) -> None:
    args: dict[str, object] = {"observation_space": spaces.Discrete(K), **kwargs}
    with pytest.raises(ConfigError, match=field):
        RNDReward(**args)  # type: ignore[arg-type]


def test_a_state_with_no_running_returns_is_refused() -> None:
    # found by the fuzz suite in CI: returns = [] was accepted and fixed n_envs = 0,
    # so that every later batch was refused
    module = RNDReward(spaces.Discrete(4), feature_dim=4, hidden_dim=8)
    module.reset(0)
    state = module.state_dict()
    bad = {**state, "module": {**state["module"], "returns": np.asarray([])}}
    before = module.state_dict()
    with pytest.raises(ConfigError, match="returns"):
        module.load_state_dict(bad)
    after = module.state_dict()
    assert before["module"]["returns"] is None and after["module"]["returns"] is None
