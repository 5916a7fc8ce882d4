"""VectorIntrinsicRewardWrapper on SyncVectorEnv, in every autoreset mode."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import sgeval.envs  # noqa: F401  (registers the sgeval envs)
from _support.toy_env import N_INPUTS, ToySensorEnv
from sgeval.errors import ConfigError, LifecycleError
from sgeval.rewards import CountReward, RNDReward, SGEReward
from sgeval.wrappers import (
    IntrinsicRewardWrapper,
    VectorIntrinsicRewardWrapper,
    module_observation_space,
    unbatch_info,
)

N_ENVS = 3


def make_vec(mode: AutoresetMode, max_steps: int = 4) -> SyncVectorEnv:
    return SyncVectorEnv(
        [lambda: ToySensorEnv(max_steps=max_steps) for _ in range(N_ENVS)], autoreset_mode=mode
    )


def test_unbatch_info() -> None:
    infos = {
        "a": np.array([1, 2, 3]),
        "_a": np.array([True, False, True]),
        "nested": {"x": np.array([4.0, 5.0, 6.0]), "_x": np.ones(3, bool)},
        "_nested": np.ones(3, bool),
        "_own": np.array([7, 8, 9]),  # a user key starting with "_" (no "own" key)
        "shared": "text",
    }
    assert unbatch_info(infos, 0, 3) == {"a": 1, "nested": {"x": 4.0}, "_own": 7, "shared": "text"}
    assert "a" not in unbatch_info(infos, 1, 3)


def test_next_step_autoreset_steps_are_skipped() -> None:
    module = CountReward()
    env = VectorIntrinsicRewardWrapper(make_vec(AutoresetMode.NEXT_STEP), module)
    env.reset(seed=0)
    real = 0
    pending_reset = np.zeros(N_ENVS, bool)
    for _ in range(12):
        _, rewards, term, trunc, infos = env.step(np.ones(N_ENVS, dtype=np.int64))
        # reset steps: intrinsic 0, components masked, extrinsic 0
        np.testing.assert_array_equal(infos["intrinsic"][pending_reset], 0.0)
        np.testing.assert_array_equal(infos["count"]["_count"], ~pending_reset)
        np.testing.assert_array_equal(infos["_count"], ~pending_reset)
        assert np.all(infos["intrinsic"][~pending_reset] > 0)
        np.testing.assert_allclose(rewards, infos["extrinsic"] + infos["intrinsic"])
        real += int((~pending_reset).sum())
        pending_reset = term | trunc
    assert sum(module.counts.values()) == real
    assert pending_reset.any() or real < 12 * N_ENVS  # some resets did happen
    assert module.n_updates == 12


def test_same_step_uses_the_true_final_obs() -> None:
    """Always right from cell 0: after 4 steps the last transition ends in cell 4."""
    module = CountReward()
    env = VectorIntrinsicRewardWrapper(make_vec(AutoresetMode.SAME_STEP, max_steps=4), module)
    env.reset(seed=0)
    for _ in range(4):
        obs, _, _, trunc, _infos = env.step(np.ones(N_ENVS, dtype=np.int64))
    assert trunc.all()
    np.testing.assert_array_equal(obs, 0)  # already reset
    assert module.counts == {1: N_ENVS, 2: N_ENVS, 3: N_ENVS, 4: N_ENVS}
    # the next transition starts from the reset obs 0
    env.step(np.ones(N_ENVS, dtype=np.int64))
    assert module.counts[1] == 2 * N_ENVS


def test_disabled_mode_with_reset_mask() -> None:
    module = CountReward()
    env = VectorIntrinsicRewardWrapper(make_vec(AutoresetMode.DISABLED, max_steps=5), module)
    env.reset(seed=0)
    env.step(np.ones(N_ENVS, dtype=np.int64))
    env.step(np.ones(N_ENVS, dtype=np.int64))  # every env in cell 2
    env.reset(options={"reset_mask": np.array([True, False, True])})
    env.step(np.zeros(N_ENVS, dtype=np.int64))  # left: reset envs stay at 0, env 1 goes 2 -> 1
    assert module.counts == {1: N_ENVS + 1, 2: N_ENVS, 0: 2}


def test_sge_sensors_and_components_match_single_env_streams() -> None:
    """Each env's SGE stream equals that env run alone through the single-env wrapper."""
    vec = VectorIntrinsicRewardWrapper(
        make_vec(AutoresetMode.NEXT_STEP, max_steps=50), SGEReward(predictor="last")
    )
    vec.reset(seed=10)
    singles = [
        IntrinsicRewardWrapper(ToySensorEnv(max_steps=50), SGEReward(predictor="last"))
        for _ in range(N_ENVS)
    ]
    for i, s in enumerate(singles):
        s.reset(seed=10 + i)
    rng = np.random.default_rng(0)
    for _ in range(6):
        actions = rng.integers(0, 2, size=N_ENVS)
        _, _, _, _, infos = vec.step(actions)
        for i, s in enumerate(singles):
            _, _, _, _, info = s.step(int(actions[i]))
            assert infos["intrinsic"][i] == info["intrinsic"]
            for key in ("curiosity", "fear", "E", "R"):
                assert infos["sge"][key][i] == info["sge"][key]
    assert all(ev.n_actions == 6 for ev in vec.module.evaluators)


def test_weights_multiply_and_update_every() -> None:
    module = CountReward(weight=2.0)
    env = VectorIntrinsicRewardWrapper(
        make_vec(AutoresetMode.NEXT_STEP), module, weight=0.5, update_every=2
    )
    env.reset(seed=0)
    _, _, _, _, infos = env.step(np.ones(N_ENVS, dtype=np.int64))
    np.testing.assert_allclose(infos["intrinsic"], 1.0)
    assert module.n_updates == 0
    env.step(np.ones(N_ENVS, dtype=np.int64))
    assert module.n_updates == 1 and sum(module.counts.values()) == 2 * N_ENVS


def test_seeded_reset_restarts_the_module_with_n_envs() -> None:
    module = SGEReward(predictor="last")
    env = VectorIntrinsicRewardWrapper(make_vec(AutoresetMode.NEXT_STEP), module)
    env.reset(seed=[4, 5, 6])
    assert module.seed == 4 and len(module.evaluators) == N_ENVS
    env.step(np.ones(N_ENVS, dtype=np.int64))
    env.reset()  # unseeded: the stream goes on
    assert all(ev.n_actions == 1 for ev in module.evaluators)
    env.reset(seed=1)
    assert all(ev.n_actions == 0 for ev in module.evaluators)


def test_dict_observations_are_flattened() -> None:
    single = gym.make("sgeval/NoisyTVGrid-v0")
    flat = module_observation_space(single.observation_space)
    assert isinstance(flat, gym.spaces.Box)
    vec = gym.make_vec("sgeval/NoisyTVGrid-v0", num_envs=2, vectorization_mode="sync")
    module = RNDReward(flat)
    env = VectorIntrinsicRewardWrapper(vec, module)
    env.reset(seed=0)
    _, _, _, _, infos = env.step(np.zeros(2, dtype=np.int64))
    assert infos["rnd"]["prediction_error"].shape == (2,)
    counted = IntrinsicRewardWrapper(gym.make("sgeval/NoisyTVGrid-v0"), CountReward())
    counted.reset(seed=0)
    counted.step(0)
    (key,) = counted.module.counts  # type: ignore[attr-defined]
    assert len(key) == flat.shape[0]


def test_sensor_array_reaches_the_batch() -> None:
    seen = []

    class Spy(CountReward):
        def _compute(self, batch):  # type: ignore[no-untyped-def]
            seen.append(batch.sensors)
            return super()._compute(batch)

    env = VectorIntrinsicRewardWrapper(make_vec(AutoresetMode.NEXT_STEP), Spy())
    env.reset(seed=0)
    env.step(np.ones(N_ENVS, dtype=np.int64))
    assert seen[0] is not None and seen[0].shape == (1, N_ENVS, N_INPUTS)


def test_step_before_reset_and_config_errors() -> None:
    env = VectorIntrinsicRewardWrapper(make_vec(AutoresetMode.NEXT_STEP), CountReward())
    with pytest.raises(LifecycleError, match="reset"):
        env.step(np.ones(N_ENVS, dtype=np.int64))
    with pytest.raises(ConfigError, match="env"):
        VectorIntrinsicRewardWrapper(ToySensorEnv(), CountReward())  # type: ignore[arg-type]
    for kwargs, field in [
        ({"module": None}, "module"),
        ({"weight": "1"}, "weight"),
        ({"update_every": 0}, "update_every"),
        ({"sensor_key": 0}, "sensor_key"),
        ({"reseed_module": 1}, "reseed_module"),
    ]:
        args: dict[str, object] = {"module": CountReward(), **kwargs}
        with pytest.raises(ConfigError, match=field):
            VectorIntrinsicRewardWrapper(make_vec(AutoresetMode.NEXT_STEP), **args)  # type: ignore[arg-type]
