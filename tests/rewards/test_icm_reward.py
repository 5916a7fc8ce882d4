"""ICMReward: learning, encodings and the effect of every constructor argument."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces

from sgeval.errors import ConfigError, InputError
from sgeval.rewards import ICMReward, TransitionBatch

K = 8


def cycle_batch() -> TransitionBatch:
    """Deterministic transitions s -> s+1 (mod K) under action s mod 3, as one batch."""
    s = np.arange(K)
    return TransitionBatch(
        obs=s[:, None], actions=(s % 3)[:, None], next_obs=((s + 1) % K)[:, None]
    )


def make(**kw: object) -> ICMReward:
    return ICMReward(spaces.Discrete(K), spaces.Discrete(3), **kw)  # type: ignore[arg-type]


def means(m: ICMReward, batch: TransitionBatch, n_updates: int) -> list[dict[str, float]]:
    out = []
    for _ in range(n_updates):
        m.compute(batch)
        out.append({k: float(v.mean()) for k, v in m.components.items()})
        m.update(batch)
    return out


def test_losses_fall_on_deterministic_transitions() -> None:
    m = make()
    m.reset(0)
    hist = means(m, cycle_batch(), 150)
    assert hist[-1]["forward_error"] < 0.2 * hist[0]["forward_error"]
    assert hist[-1]["inverse_loss"] < 0.2 * hist[0]["inverse_loss"]
    # cross-entropy of a uniform guess over 3 actions at the start
    assert hist[0]["inverse_loss"] == pytest.approx(np.log(3), rel=0.3)


def test_reward_is_eta_half_squared_forward_error() -> None:
    m = make(eta=3.0)
    m.reset(0)
    out = m.compute(cycle_batch())
    np.testing.assert_allclose(out, 3.0 * m.components["forward_error"])
    assert np.all(out > 0)


def test_box_observations_and_box_actions() -> None:
    """Continuous, deterministic dynamics s' = s + a/2: both losses fall."""
    rng = np.random.default_rng(0)
    m = ICMReward(spaces.Box(-1, 1, (2, 2)), spaces.Box(-1, 1, (2,)))
    m.reset(0)
    obs = rng.normal(size=(5, 3, 2, 2))
    act = rng.uniform(-1, 1, size=(5, 3, 2))
    b = TransitionBatch(obs, act, obs + 0.5 * act[..., None])
    first = m.compute(b).mean()
    inv0 = m.components["inverse_loss"].mean()
    for _ in range(100):
        m.update(b)
    assert m.compute(b).mean() < 0.2 * first
    assert m.components["inverse_loss"].mean() < 0.2 * inv0


def test_custom_obs_encoder() -> None:
    calls = []

    def enc(obs: np.ndarray) -> np.ndarray:
        calls.append(obs.shape)
        return np.stack([np.cos(obs), np.sin(obs)], axis=1)

    m = ICMReward(spaces.Discrete(K), spaces.Discrete(3), obs_encoder=enc, encoded_dim=2)
    m.reset(0)
    assert m.compute(cycle_batch()).shape == (K, 1)
    assert calls == [(K,), (K,)]
    bad = ICMReward(spaces.Discrete(K), spaces.Discrete(3), obs_encoder=enc, encoded_dim=3)
    bad.reset(0)
    with pytest.raises(InputError, match="obs_encoder"):
        bad.compute(cycle_batch())


def test_values_outside_the_spaces_are_rejected() -> None:
    m = make()
    m.reset(0)
    with pytest.raises(InputError, match="obs"):
        m.compute(TransitionBatch(np.full((1, 1), K), np.zeros((1, 1), int), np.zeros((1, 1), int)))
    with pytest.raises(InputError, match="actions"):
        m.compute(TransitionBatch(np.zeros((1, 1), int), np.full((1, 1), 5), np.zeros((1, 1), int)))
    box = ICMReward(spaces.Box(-1, 1, (3,)), spaces.Discrete(3))
    box.reset(0)
    with pytest.raises(InputError, match="obs"):
        box.compute(
            TransitionBatch(np.zeros((1, 1, 2)), np.zeros((1, 1), int), np.zeros((1, 1, 2)))
        )


BASE = {"feature_dim": 32, "hidden_dim": 64, "beta": 0.2, "eta": 1.0, "lr": 1e-3, "n_epochs": 1}


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("feature_dim", 8),
        ("hidden_dim", 16),
        ("beta", 0.9),
        ("eta", 2.0),
        ("lr", 1e-2),
        ("n_epochs", 3),
    ],
)
def test_each_argument_changes_behaviour(field: str, value: object) -> None:
    batch = cycle_batch()
    a, b = make(**BASE), make(**{**BASE, field: value})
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
        ({"hidden_dim": 1.5}, "hidden_dim"),
        ({"beta": 1.5}, "beta"),
        ({"eta": 0.0}, "eta"),
        ({"lr": -1.0}, "lr"),
        ({"n_epochs": 0}, "n_epochs"),
        ({"obs_encoder": 3, "encoded_dim": 2}, "obs_encoder"),
        ({"obs_encoder": np.asarray}, "encoded_dim"),
        ({"encoded_dim": 4}, "obs_encoder"),
        ({"observation_space": "box"}, "observation_space"),
        ({"observation_space": spaces.Dict({"a": spaces.Discrete(2)})}, "observation_space"),
        ({"action_space": spaces.MultiBinary(3)}, "action_space"),
    ],
)
def test_config_errors_name_the_field(kwargs: dict[str, object], field: str) -> None:
    args: dict[str, object] = {
        "observation_space": spaces.Discrete(K),
        "action_space": spaces.Discrete(3),
        **kwargs,
    }
    with pytest.raises(ConfigError, match=field):
        ICMReward(**args)  # type: ignore[arg-type]
