"""Fuzz: environments (constructors, reset options, steps), layouts, reward modules and
their batches, and the Q-learning agent: only sgeval errors, no change on rejection."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from _support.fuzz import (
    FUZZ,
    FUZZ_SLOW,
    junk,
    junk_scalar,
    no_nan,
    rejected_changes_nothing,
    run_clean,
    same,
    tampered,
)
from sgeval.agents import QLearningAgent
from sgeval.envs import NoisyTVGrid, VibrationCorridor, VibrationGrid, parse_layout
from sgeval.errors import ConfigError, InputError
from sgeval.rewards import CountReward, SGEReward, TransitionBatch

ENVS = {
    "grid": (VibrationGrid, ["layouts", "switch_after", "max_steps", "n_inputs", "amplitudes",
                             "signal", "reward_mode", "goal_reward", "period"]),
    "corridor": (VibrationCorridor, ["layout", "n_inputs", "amplitudes", "signal", "max_steps",
                                     "step_reward", "period"]),
    "noisy_tv": (NoisyTVGrid, ["layout", "max_steps", "n_inputs", "obs_mode",
                               "n_tv_features", "learnable_phase", "tv_feature_scale"]),
}  # fmt: skip


def _env_state(env: Any) -> dict[str, Any]:
    return {
        "rng": copy.deepcopy(env.np_random.bit_generator.state),
        **{
            k: copy.deepcopy(getattr(env, k)) for k in ("cell", "steps", "trial") if hasattr(env, k)
        },
    }


@pytest.mark.parametrize("kind", list(ENVS))
@settings(FUZZ_SLOW, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_env_constructor_and_reset_contract(kind: str, data: st.DataObject) -> None:
    cls, keys = ENVS[kind]
    key = data.draw(st.sampled_from(keys))
    run_clean(lambda: cls(**{key: data.draw(junk)}))
    env = cls()
    env.reset(seed=3)
    env.step(0)
    seed = data.draw(st.one_of(st.none(), junk_scalar))
    options = data.draw(
        st.one_of(st.none(), junk, st.dictionaries(st.sampled_from(["trial", "x"]), junk_scalar))
    )
    before = _env_state(env)
    ok, _ = run_clean(lambda: env.reset(seed=seed, options=options))
    if not ok:  # reset validates its options before reseeding
        assert same(_env_state(env), before)
    run_clean(lambda: env.step(data.draw(junk)))


def test_reproducer_reset_with_bad_options_does_not_reseed() -> None:
    env = VibrationGrid()
    env.reset(seed=1)
    draws = env.np_random.random()
    env.reset(seed=1)
    with pytest.raises(ConfigError):
        env.reset(seed=2, options={"trial": -1})
    assert env.np_random.random() == draws  # still the stream of seed 1


@FUZZ
@given(rows=junk)
def test_layout_parser_contract(rows: Any) -> None:
    run_clean(lambda: parse_layout(rows))


def _batch(rng: np.random.Generator, n_steps: int = 3, n_envs: int = 2) -> TransitionBatch:
    return TransitionBatch(
        obs=rng.integers(0, 4, size=(n_steps, n_envs)),
        actions=rng.integers(0, 3, size=(n_steps, n_envs)),
        next_obs=rng.integers(0, 4, size=(n_steps, n_envs)),
        sensors=rng.uniform(-2, 2, size=(n_steps, n_envs, 6)),
    )


MODULES = {
    "sge": lambda: SGEReward("proposed", predictor="last"),
    "sge-prototype": lambda: SGEReward("prototype", predictor="mean"),
    "count": lambda: CountReward(),
}


@pytest.mark.parametrize("name", list(MODULES))
@FUZZ
@given(data=st.data())
def test_reward_compute_contract(name: str, data: st.DataObject) -> None:
    rng = np.random.default_rng(0)
    module = MODULES[name]()
    module.reset(0)
    module.compute(_batch(rng))
    module.update(_batch(rng))
    batch = _batch(rng)
    sensors = np.array(batch.sensors)
    t, e = data.draw(st.integers(0, 2)), data.draw(st.integers(0, 1))
    sensors[t, e, data.draw(st.integers(0, 5))] = data.draw(
        st.sampled_from([np.nan, np.inf, 1e308, -1e200, 0.5])
    )
    bad = TransitionBatch(batch.obs, batch.actions, batch.next_obs, sensors=sensors)
    ok, out = rejected_changes_nothing(module, lambda: module.compute(bad))
    if ok:
        assert no_nan(out)
    # hostile batches are refused when they are built
    field = data.draw(st.sampled_from(["obs", "actions", "next_obs", "sensors", "valid", "infos"]))
    parts: dict[str, Any] = {"obs": batch.obs, "actions": batch.actions, "next_obs": batch.next_obs}
    parts[field] = data.draw(junk)
    run_clean(lambda: TransitionBatch(**parts))


@pytest.mark.parametrize("name", list(MODULES))
@settings(FUZZ, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_reward_load_state_dict_on_tampered_dicts(name: str, data: st.DataObject) -> None:
    rng = np.random.default_rng(1)
    module = MODULES[name]()
    module.reset(0)
    module.compute(_batch(rng))
    module.update(_batch(rng))
    state = data.draw(tampered(module.state_dict()))
    rejected_changes_nothing(module, lambda: module.load_state_dict(state))
    ok, out = run_clean(lambda: module.compute(_batch(rng)))
    assert ok and no_nan(out)


def test_reproducer_count_reward_rejects_negative_counts() -> None:
    module = CountReward()
    module.reset(0)
    state = module.state_dict()
    state["module"] = {"counts": [(3, -5)]}
    with pytest.raises(ConfigError, match="counts"):
        module.load_state_dict(state)
    assert module.counts == {}


def test_reproducer_sge_batch_validated_before_evaluation() -> None:
    rng = np.random.default_rng(2)
    module = SGEReward("proposed", predictor="last")
    module.reset(0)
    module.compute(_batch(rng))
    batch = _batch(rng)
    sensors = np.array(batch.sensors)
    sensors[-1, -1, 0] = np.nan  # the last transition of the batch is bad
    before = copy.deepcopy(module.state_dict())
    with pytest.raises(InputError, match=r"step 2, env 1"):
        module.compute(TransitionBatch(batch.obs, batch.actions, batch.next_obs, sensors=sensors))
    assert same(module.state_dict(), before)


@pytest.mark.skipif(
    pytest.importorskip("torch", reason="torch not installed") is None, reason="no torch"
)
@pytest.mark.parametrize("name", ["icm", "rnd"])
@settings(FUZZ_SLOW, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_torch_modules_load_state_dict_on_tampered_dicts(name: str, data: st.DataObject) -> None:
    from gymnasium import spaces

    from sgeval.rewards import ICMReward, RNDReward

    obs_space = spaces.Discrete(4)
    module = (
        ICMReward(obs_space, spaces.Discrete(3), feature_dim=4, hidden_dim=8)
        if name == "icm"
        else RNDReward(obs_space, feature_dim=4, hidden_dim=8)
    )
    rng = np.random.default_rng(3)
    module.reset(0)
    module.update(_batch(rng))
    state = module.state_dict()
    top = data.draw(st.sampled_from(["name", "seed", "n_envs", "n_updates", "moments", "module"]))
    if top == "module":
        sub = data.draw(st.sampled_from(sorted(state["module"])))
        state = {**state, "module": {**state["module"], sub: data.draw(junk)}}
    else:
        state = {**state, top: data.draw(junk)}
    rejected_changes_nothing(module, lambda: module.load_state_dict(state))
    ok, out = run_clean(lambda: module.compute(_batch(rng)))
    assert ok and no_nan(out)


@FUZZ
@given(data=st.data())
@example(data=None)
def test_agent_contract(data: st.DataObject | None) -> None:
    agent = QLearningAgent(6, 4, seed=0)
    for s in range(5):
        agent.update(s, s % 4, 1.0, s + 1, False)
    if data is None:  # the reproducer of issue 11
        before = copy.deepcopy(agent.state_dict())
        with pytest.raises(InputError, match="terminated"):
            agent.update(0, 1, 1.0, 1, terminated="x")  # type: ignore[arg-type]
        assert same(agent.state_dict(), before)
        return
    key = data.draw(st.sampled_from(["alpha", "gamma", "epsilon", "q_init", "seed", "n_states"]))
    kwargs = {"n_states": 3, "n_actions": 2, key: data.draw(junk)}
    run_clean(lambda: QLearningAgent(**kwargs))
    args: list[Any] = [data.draw(st.one_of(junk_scalar, st.integers(0, 6))) for _ in range(4)]
    terminated: Any = data.draw(st.one_of(st.booleans(), junk_scalar))
    ok, td = rejected_changes_nothing(
        agent, lambda: agent.update(args[0], args[1], args[2], args[3], terminated)
    )
    if ok:
        assert np.isfinite(td)
    rejected_changes_nothing(agent, lambda: agent.act(data.draw(junk_scalar)))
    state = data.draw(tampered(agent.state_dict()))
    rejected_changes_nothing(agent, lambda: agent.load_state_dict(state))
    assert 0 <= agent.act(0) < 4
