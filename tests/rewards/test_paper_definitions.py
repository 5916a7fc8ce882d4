"""ICM and RND as Pathak et al. (2017) and Burda et al. (2018) define them (issue 12, item 7)."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces

from sgeval.errors import ConfigError
from sgeval.rewards import ICMReward, RNDReward, TransitionBatch
from sgeval.rewards.moments import RunningMoments, update_moments

pytest.importorskip("torch")

K = 6


def cycle_batch() -> TransitionBatch:
    s = np.arange(K)
    return TransitionBatch(
        obs=s[:, None], actions=(s % 3)[:, None], next_obs=((s + 1) % K)[:, None]
    )


def encoder_changed(detach_forward: bool) -> bool:
    """Whether one update on the forward loss alone (beta = 1) moves the encoder."""
    m = ICMReward(spaces.Discrete(K), spaces.Discrete(3), beta=1.0, detach_forward=detach_forward)
    m.reset(0)
    before = m.state_dict()["module"]["encoder"]
    m.update(cycle_batch())
    after = m.state_dict()["module"]["encoder"]
    return any(not np.array_equal(before[k].numpy(), after[k].numpy()) for k in before)


def test_icm_forward_loss_trains_the_encoder_unless_detached() -> None:
    assert encoder_changed(detach_forward=False)
    assert not encoder_changed(detach_forward=True)


def test_icm_default_is_the_papers_joint_loss() -> None:
    assert ICMReward(spaces.Discrete(K), spaces.Discrete(3)).detach_forward is False
    with pytest.raises(ConfigError, match="detach_forward"):
        ICMReward(spaces.Discrete(K), spaces.Discrete(3), detach_forward="no")  # type: ignore[arg-type]


def image_batch(rng: np.random.Generator, shape: tuple[int, ...]) -> TransitionBatch:
    obs = rng.integers(0, 256, size=(4, 2, *shape), dtype=np.uint8)
    nxt = rng.integers(0, 256, size=(4, 2, *shape), dtype=np.uint8)
    return TransitionBatch(obs=obs, actions=rng.integers(0, 3, size=(4, 2)), next_obs=nxt)


def test_uint8_images_are_scaled_to_unit_interval() -> None:
    """ICM on uint8 pixels equals ICM on the same pixels divided by 255."""
    shape = (5, 5, 3)
    batch = image_batch(np.random.default_rng(0), shape)
    pixels = ICMReward(spaces.Box(0, 255, shape, np.uint8), spaces.Discrete(3))
    unit = ICMReward(spaces.Box(0.0, 1.0, shape, np.float32), spaces.Discrete(3))
    pixels.reset(1)
    unit.reset(1)
    scaled = TransitionBatch(
        obs=(batch.obs / 255.0).astype(np.float32),
        actions=batch.actions,
        next_obs=(batch.next_obs / 255.0).astype(np.float32),
    )
    r_pixels = pixels.compute(batch)
    np.testing.assert_allclose(r_pixels, unit.compute(scaled), rtol=1e-5)
    assert float(r_pixels.max()) < 10.0  # not the hundreds of thousands of raw pixels


@pytest.mark.parametrize("cls", ["icm", "rnd"])
def test_nature_cnn_encoder_on_images(cls: str) -> None:
    shape = (36, 40, 3)
    space = spaces.Box(0, 255, shape, np.uint8)
    m = (
        ICMReward(space, spaces.Discrete(3), encoder="cnn")
        if cls == "icm"
        else RNDReward(space, encoder="cnn")
    )
    m.reset(0)
    batch = image_batch(np.random.default_rng(2), shape)
    out = m.compute(batch)
    assert out.shape == (4, 2) and np.all(np.isfinite(out))
    m.update(batch)
    convs = [k for k in m.state_dict()["module"]["predictor" if cls == "rnd" else "encoder"]]
    assert any(k.endswith("weight") and k.startswith("1.") for k in convs)  # a conv layer


def test_nature_cnn_rejects_small_images_with_the_fix() -> None:
    with pytest.raises(ConfigError, match=r"at least 36x36.*7x7.*encoder='mlp'"):
        ICMReward(spaces.Box(0, 255, (7, 7, 3), np.uint8), spaces.Discrete(3), encoder="cnn")
    with pytest.raises(ConfigError, match="encoder"):
        RNDReward(spaces.Box(0, 1, (4,)), encoder="cnn")


def test_rnd_divides_by_the_std_of_discounted_intrinsic_returns() -> None:
    """Known answer: replay the raw rewards through G <- gamma G + r per env."""
    rng = np.random.default_rng(3)
    space = spaces.Box(-2.0, 2.0, (3,), np.float32)
    raw_m = RNDReward(space, normalize=False)
    norm_m = RNDReward(space, normalize=True, gamma=0.9)
    raw_m.reset(4)
    norm_m.reset(4)
    ret = np.zeros(2)
    moments = RunningMoments.initial()
    for _ in range(5):
        obs = rng.normal(size=(3, 2, 3)).astype(np.float32)
        batch = TransitionBatch(obs, rng.integers(0, 2, (3, 2)), obs[::-1].copy())
        x = raw_m.compute(batch)
        y = norm_m.compute(batch)
        seen = []
        for t in range(3):
            ret = 0.9 * ret + x[t]
            seen.append(ret.copy())
        moments = update_moments(moments, np.concatenate(seen))
        np.testing.assert_allclose(y, x / np.sqrt(moments.var + 1e-8), rtol=1e-10)
        raw_m.update(batch)
        norm_m.update(batch)
    np.testing.assert_allclose(norm_m.returns, ret)
    # the returns are part of the state: a loaded copy continues identically
    copy = RNDReward(space, normalize=True, gamma=0.9)
    copy.load_state_dict(norm_m.state_dict())
    nxt = TransitionBatch(obs, np.zeros((3, 2), dtype=np.int64), obs)
    np.testing.assert_array_equal(copy.compute(nxt), norm_m.compute(nxt))


def test_rnd_observation_normalisation_clips_at_five() -> None:
    """Whitened inputs are clipped to [-5, 5]: an observation far off the running mean
    gives the same error as one at the clip bound."""
    space = spaces.Box(-1e6, 1e6, (2,), np.float32)
    m = RNDReward(space, normalize=False)
    m.reset(0)
    rng = np.random.default_rng(0)
    warm = rng.normal(size=(50, 1, 2)).astype(np.float32)
    m.update(TransitionBatch(warm, np.zeros((50, 1), dtype=np.int64), warm))
    mean, std = warm.reshape(-1, 2).mean(0), warm.reshape(-1, 2).std(0)
    far = (mean + 1e4 * std).astype(np.float32)[None, None]
    edge = (mean + 5.0 * std).astype(np.float32)[None, None]
    a = m.compute(TransitionBatch(far, np.zeros((1, 1), dtype=np.int64), far))
    b = m.compute(TransitionBatch(edge, np.zeros((1, 1), dtype=np.int64), edge))
    np.testing.assert_allclose(a, b, rtol=1e-4)
