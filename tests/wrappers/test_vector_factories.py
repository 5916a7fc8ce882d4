"""Issue 12 on the vector wrapper: module factories, the env's own observation for
``sensor_fn``, unencodable spaces, the batched SGE path, and equality with N single
wrappers."""

from __future__ import annotations

import functools
import gc
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import sgeval.envs  # noqa: F401  (registers the sgeval envs)
from _support.toy_env import TextObsEnv, ToySensorEnv
from sgeval.errors import ConfigError
from sgeval.evaluators import BatchedSensorEvaluator
from sgeval.rewards import CountReward, ICMReward, RNDReward, SGEReward
from sgeval.wrappers import IntrinsicRewardWrapper, VectorIntrinsicRewardWrapper

N_ENVS = 3


def toy_vec(
    mode: AutoresetMode = AutoresetMode.NEXT_STEP, max_steps: int = 20, n: int = N_ENVS
) -> SyncVectorEnv:
    return SyncVectorEnv(
        [lambda: ToySensorEnv(max_steps=max_steps) for _ in range(n)], autoreset_mode=mode
    )


def grid_vec(mode: AutoresetMode = AutoresetMode.NEXT_STEP, n: int = 2) -> Any:
    return gym.make_vec(
        "sgeval/NoisyTVGrid-v0",
        num_envs=n,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode},
    )


# --- friction 2: one module per wrapper ----------------------------------------------


def test_a_class_or_a_factory_builds_the_module() -> None:
    a = VectorIntrinsicRewardWrapper(toy_vec(), SGEReward)
    b = VectorIntrinsicRewardWrapper(toy_vec(), functools.partial(SGEReward, predictor="last"))
    assert isinstance(a.module, SGEReward) and isinstance(b.module, SGEReward)
    assert b.module.predictor == "last" and a.module is not b.module
    b.reset(seed=0)
    _, _, _, _, infos = b.step(np.ones(N_ENVS, dtype=np.int64))
    assert infos["sge"]["curiosity"].shape == (N_ENVS,)
    assert len(b.module.evaluators) == N_ENVS  # one evaluator per sub-env


def test_icm_and_rnd_classes_get_the_single_env_spaces_the_module_sees() -> None:
    env = grid_vec()
    icm = VectorIntrinsicRewardWrapper(env, ICMReward).module
    assert isinstance(icm, ICMReward)
    assert icm.action_space == env.single_action_space  # not the batched MultiDiscrete
    assert isinstance(icm.observation_space, gym.spaces.Box)  # flatten_space of the Dict
    wrapped = VectorIntrinsicRewardWrapper(grid_vec(), RNDReward)
    wrapped.reset(seed=0)
    _, _, _, _, infos = wrapped.step(np.zeros(2, dtype=np.int64))
    assert np.all(np.isfinite(infos["rnd"]["prediction_error"]))


def test_an_instance_bound_to_another_wrapper_raises_with_the_factory_form() -> None:
    module = SGEReward(predictor="last")
    first = VectorIntrinsicRewardWrapper(toy_vec(), module)
    for make in (
        lambda: VectorIntrinsicRewardWrapper(toy_vec(), module),
        lambda: IntrinsicRewardWrapper(ToySensorEnv(), module),
    ):
        with pytest.raises(ConfigError, match=r"already used") as err:
            make()
        message = str(err.value)
        assert "\n" not in message
        assert "module=SGEReward" in message and "wrapper_kwargs={'module': SGEReward}" in message
    assert first.module is module
    single = IntrinsicRewardWrapper(ToySensorEnv(), CountReward())
    with pytest.raises(ConfigError, match=r"already used"):
        VectorIntrinsicRewardWrapper(toy_vec(), single.module)


def test_a_closed_or_collected_vector_wrapper_frees_its_module() -> None:
    module = CountReward()
    first = VectorIntrinsicRewardWrapper(toy_vec(), module)
    first.close()
    second = VectorIntrinsicRewardWrapper(toy_vec(), module)
    assert second.module is module
    del second
    gc.collect()
    assert VectorIntrinsicRewardWrapper(toy_vec(), module).module is module


def test_a_bad_module_spec_raises_and_binds_nothing() -> None:
    with pytest.raises(ConfigError, match="must return an IntrinsicReward"):
        VectorIntrinsicRewardWrapper(toy_vec(), lambda: "count")  # type: ignore[arg-type,return-value]
    with pytest.raises(ConfigError, match="zero-argument callable"):
        VectorIntrinsicRewardWrapper(toy_vec(), 3)  # type: ignore[arg-type]
    module = CountReward()
    with pytest.raises(ConfigError, match="weight"):
        VectorIntrinsicRewardWrapper(toy_vec(), module, weight=float("nan"))
    # the rejected wrapper did not keep the module
    assert VectorIntrinsicRewardWrapper(toy_vec(), module).module is module


# --- frictions 3 and 4: what observation modules and sensor_fn see ---------------------


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_sensor_fn_gets_each_sub_envs_own_dict_observation(mode: AutoresetMode) -> None:
    seen: list[Any] = []

    def features(obs: Any, info: Any) -> Any:
        seen.append(obs)
        return obs["features"]

    env = VectorIntrinsicRewardWrapper(
        grid_vec(mode), SGEReward(predictor="last", sensor_fn=features)
    )
    env.reset(seed=0)
    obs, _, _, _, infos = env.step(np.array([1, 3]))
    assert len(seen) == 2
    for i, got in enumerate(seen):
        assert isinstance(got, dict) and set(got) == {"cell", "features"}
        np.testing.assert_array_equal(got["features"], obs["features"][i])
        assert got["cell"] == obs["cell"][i]
    assert np.all(np.abs(infos["intrinsic"]) <= 1.0)


def test_same_step_sensor_fn_gets_the_true_final_observation() -> None:
    seen: list[Any] = []

    def cell(obs: Any, info: Any) -> Any:
        seen.append(int(obs))
        return info["sensor"]

    env = VectorIntrinsicRewardWrapper(
        toy_vec(AutoresetMode.SAME_STEP, max_steps=2),
        SGEReward(predictor="last", sensor_fn=cell),
    )
    env.reset(seed=0)
    env.step(np.ones(N_ENVS, dtype=np.int64))
    obs, _, _, trunc, _ = env.step(np.ones(N_ENVS, dtype=np.int64))
    assert trunc.all()
    np.testing.assert_array_equal(obs, 0)  # already reset ...
    assert seen == [1] * N_ENVS + [2] * N_ENVS  # ... but sensor_fn saw the final cell


def text_vec() -> SyncVectorEnv:
    return SyncVectorEnv([TextObsEnv for _ in range(N_ENVS)])


def test_a_module_that_reads_no_observation_works_on_a_text_space() -> None:
    env = VectorIntrinsicRewardWrapper(text_vec(), SGEReward(predictor="last"))
    env.reset(seed=0)
    obs, _, _, _, infos = env.step(np.ones(N_ENVS, dtype=np.int64))
    assert tuple(obs["mission"]) == ("go right",) * N_ENVS
    assert np.all(np.isfinite(infos["intrinsic"]))


@pytest.mark.parametrize("module", [CountReward, CountReward(), RNDReward])
def test_unencodable_space_gets_the_one_line_error(module: Any) -> None:
    with pytest.raises(ConfigError) as err:
        VectorIntrinsicRewardWrapper(text_vec(), module)
    msg = str(err.value)
    assert "\n" not in msg
    assert "observation_space['mission'] is a Text" in msg
    assert "minigrid.wrappers.ImgObsWrapper" in msg


def test_reading_modules_still_get_dict_observations_flattened() -> None:
    env = VectorIntrinsicRewardWrapper(grid_vec(), CountReward())
    env.reset(seed=0)
    env.step(np.array([1, 1]))
    one: Any = gym.make("sgeval/NoisyTVGrid-v0").unwrapped
    keys = list(env.module.counts)  # type: ignore[attr-defined]
    assert keys and all(len(k) == one.layout.n_cells + one.n_features for k in keys)


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_minigrid_vector_env() -> None:
    pytest.importorskip("minigrid")
    from minigrid.wrappers import ImgObsWrapper

    from sgeval.adapters import MotionSensor

    raw = SyncVectorEnv([lambda: gym.make("MiniGrid-Empty-5x5-v0") for _ in range(2)])
    with pytest.raises(ConfigError, match=r"\['mission'\] is a MissionSpace.*ImgObsWrapper"):
        VectorIntrinsicRewardWrapper(raw, ICMReward)
    sge = VectorIntrinsicRewardWrapper(
        SyncVectorEnv(
            [
                lambda: MotionSensor(gym.make("MiniGrid-Empty-5x5-v0"), n_inputs=20, seed=0)
                for _ in range(2)
            ]
        ),
        SGEReward(predictor="last"),
    )
    sge.reset(seed=0)
    _, _, _, _, infos = sge.step(np.array([2, 2]))  # forward
    assert np.all(np.isfinite(infos["intrinsic"]))
    icm = VectorIntrinsicRewardWrapper(
        SyncVectorEnv([lambda: ImgObsWrapper(gym.make("MiniGrid-Empty-5x5-v0"))] * 2), ICMReward
    )
    icm.reset(seed=0)
    _, _, _, _, infos = icm.step(np.array([2, 1]))
    assert np.all(infos["icm"]["forward_error"] < 10.0)


# --- speed across sub-envs: one batched evaluation per vector step ---------------------


def test_sge_evaluates_all_sub_envs_in_one_batched_call_per_step(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    calls: list[int] = []
    original = BatchedSensorEvaluator.evaluate_actions

    def spy(self: BatchedSensorEvaluator, actions: Any) -> Any:
        calls.append(sum(a is not None for a in actions))
        return original(self, actions)

    monkeypatch.setattr(BatchedSensorEvaluator, "evaluate_actions", spy)
    computes: list[int] = []

    class CountingSGE(SGEReward):
        def _compute(self, batch: Any) -> Any:
            computes.append(batch.n_envs)
            return super()._compute(batch)

    env = VectorIntrinsicRewardWrapper(toy_vec(max_steps=3), functools.partial(CountingSGE))
    env.reset(seed=0)
    for _ in range(4):  # step 4 resets every env (NEXT_STEP): no action to evaluate
        env.step(np.ones(N_ENVS, dtype=np.int64))
    assert computes == [N_ENVS] * 4
    assert calls == [N_ENVS] * 3


# --- the vector wrapper equals N single wrappers, bit for bit --------------------------


def run_vector_and_singles(
    make_env: Any, module: Any, mode: AutoresetMode, n_steps: int, seed: int = 10
) -> None:
    vec = VectorIntrinsicRewardWrapper(
        SyncVectorEnv([make_env for _ in range(N_ENVS)], autoreset_mode=mode), module
    )
    vec.reset(seed=seed)
    singles = [IntrinsicRewardWrapper(make_env(), module) for _ in range(N_ENVS)]
    for i, s in enumerate(singles):
        s.reset(seed=seed + i)  # what SyncVectorEnv gives sub-env i
    rng = np.random.default_rng(0)
    resetting = np.zeros(N_ENVS, dtype=np.bool_)
    finished_any = False
    for _ in range(n_steps):
        actions = rng.integers(0, vec.single_action_space.n, size=N_ENVS)  # type: ignore[attr-defined]
        _, rewards, term, trunc, infos = vec.step(actions)
        for i, s in enumerate(singles):
            if resetting[i]:  # NEXT_STEP: this vector step only reset env i
                assert infos["intrinsic"][i] == 0.0 and not infos["_sge"][i]
                continue
            _, reward, t, tr, info = s.step(int(actions[i]))
            assert rewards[i] == reward and infos["intrinsic"][i] == info["intrinsic"]
            for key, value in info["sge"].items():
                assert infos["sge"][key][i] == value or (
                    np.isnan(value) and np.isnan(infos["sge"][key][i])
                )
            assert (t, tr) == (term[i], trunc[i])
            if t or tr:
                finished_any = True
                s.reset()  # unseeded, as the vector env's autoreset
        resetting = (term | trunc) if mode == AutoresetMode.NEXT_STEP else resetting
    assert finished_any  # the comparison crossed episode ends


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_equals_single_wrappers_with_the_svr_predictor(mode: AutoresetMode) -> None:
    run_vector_and_singles(
        functools.partial(ToySensorEnv, max_steps=7), SGEReward, mode, n_steps=16
    )


def test_vector_equals_single_wrappers_with_sensor_fn_on_dict_observations() -> None:
    factory = functools.partial(
        SGEReward, predictor="last", sensor_fn=lambda obs, info: obs["features"]
    )
    run_vector_and_singles(
        lambda: gym.make("sgeval/NoisyTVGrid-v0", max_steps=6),
        factory,
        AutoresetMode.NEXT_STEP,
        n_steps=14,
    )


# --- env_checker-style sanity ----------------------------------------------------------


def rollout(env: VectorIntrinsicRewardWrapper, seed: int, n: int) -> list[Any]:
    out: list[Any] = [env.reset(seed=seed)[0]]
    rng = np.random.default_rng(seed)
    for _ in range(n):
        step = env.step(rng.integers(0, 4, size=env.num_envs))
        out.append((*step[:4], {k: step[4][k] for k in ("intrinsic", "extrinsic", "sge")}))
    return out


def test_env_checker_style_sanity() -> None:
    factory = functools.partial(
        SGEReward, predictor="last", sensor_fn=lambda obs, info: obs["features"]
    )
    inner = grid_vec()
    env = VectorIntrinsicRewardWrapper(inner, factory)
    assert env.observation_space == inner.observation_space
    assert env.action_space == inner.action_space
    assert env.single_observation_space == inner.single_observation_space
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    for _ in range(5):
        obs, rewards, term, trunc, infos = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
        assert rewards.shape == (2,) and rewards.dtype == np.float64
        assert term.dtype == np.bool_ and trunc.dtype == np.bool_
        for key in ("intrinsic", "extrinsic", "sge"):
            assert infos["_" + key].shape == (2,)
        np.testing.assert_array_equal(rewards, infos["extrinsic"] + infos["intrinsic"])
    # a seeded reset reproduces the whole run, the intrinsic rewards included
    assert data_equivalence(rollout(env, 5, 8), rollout(env, 5, 8))
    env.close()
