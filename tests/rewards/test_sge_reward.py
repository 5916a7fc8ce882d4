"""SGEReward: wiring to SensorEvaluator, and property tests of the curiosity/fear idea.

The property tests run the paper's defaults (method "proposed", the SVR predictor,
default constants) and assert only what was measured to hold; see the docstrings
for what was measured where the expected behaviour did not appear.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sgeval.errors import ConfigError, InputError
from sgeval.evaluators import ProposedConstants, SensorEvaluator
from sgeval.predictors import LastValuePredictor
from sgeval.rewards import SGEReward, TransitionBatch

N = 100  # inputs per action, as in the paper


def sensor_batch(
    sensors: np.ndarray,
    infos: list[list[dict[str, object]]] | None = None,
    with_sensors: bool = True,
) -> TransitionBatch:
    """A batch whose only content is the sensor inputs, shape (n_steps, n_envs, n)."""
    n_steps, n_envs = sensors.shape[:2]
    zeros = np.zeros((n_steps, n_envs))
    return TransitionBatch(
        zeros, zeros, zeros, sensors=sensors if with_sensors else None, infos=infos
    )


def run_actions(module: SGEReward, actions: np.ndarray) -> dict[str, np.ndarray]:
    """Feed actions (n_actions, n) one at a time to env 0; per-action components."""
    if not module.ready:
        module.reset(0)
    out: dict[str, list[float]] = {k: [] for k in SGEReward.component_names}
    for psis in actions:
        module.compute(sensor_batch(psis[None, None]))
        for k in out:
            out[k].append(float(module.components[k][0, 0]))
    return {k: np.array(v) for k, v in out.items()}


# ---------------------------------------------------------------- wiring


def test_reward_is_the_evaluators_R_and_components_its_means() -> None:
    rng = np.random.default_rng(0)
    psis = 2.5 * rng.uniform(-1, 1, size=(3, N))
    module = SGEReward()
    module.reset(0)
    ref = SensorEvaluator("proposed", predictor="svr")
    for p in psis:
        out = module.compute(sensor_batch(p[None, None]))
        R, rec = ref.evaluate_action(p)
        assert out[0, 0] == R
        assert module.components["R"][0, 0] == R
        assert module.components["curiosity"][0, 0] == np.mean(rec.EC)
        assert module.components["fear"][0, 0] == np.mean(rec.EF)
        assert module.components["E"][0, 0] == np.mean(rec.E)
        np.testing.assert_array_equal(module.last_records[0].EC, rec.EC)


def test_previous_method_has_nan_curiosity_and_fear() -> None:
    module = SGEReward("previous")
    module.reset(0)
    out = module.compute(sensor_batch(np.full((1, 1, N), 0.5)))
    assert np.isfinite(out).all()
    assert np.isnan(module.components["curiosity"]).all()
    assert np.isnan(module.components["fear"]).all()
    assert np.isfinite(module.components["E"]).all()


def test_sensor_sources_and_precedence() -> None:
    rng = np.random.default_rng(1)
    a, b = rng.uniform(-1, 1, N), rng.uniform(-1, 1, N)
    ref = SensorEvaluator("proposed", predictor="svr")
    R_a = ref.evaluate_action(a)[0]
    infos = [[{"sensor": a, "accel": a}]]

    from_info = SGEReward()
    from_info.reset(0)
    assert from_info.compute(sensor_batch(a[None, None], infos, with_sensors=False))[0, 0] == R_a

    by_key = SGEReward(sensor_key="accel")
    by_key.reset(0)
    assert by_key.compute(sensor_batch(a[None, None], [[{"accel": a}]], False))[0, 0] == R_a

    # batch.sensors win over info[sensor_key]
    sens_first = SGEReward()
    sens_first.reset(0)
    assert sens_first.compute(sensor_batch(a[None, None], [[{"sensor": b}]]))[0, 0] == R_a

    # sensor_fn wins over both, and receives (next_obs, info)
    seen: list[tuple[object, object]] = []

    def fn(obs: object, info: object) -> np.ndarray:
        seen.append((obs, info))
        return a

    by_fn = SGEReward(sensor_fn=fn)
    by_fn.reset(0)
    assert by_fn.compute(sensor_batch(b[None, None], [[{"sensor": b}]]))[0, 0] == R_a
    assert seen[0][1] == {"sensor": b}


def test_missing_sensors_raise_input_error_naming_the_key() -> None:
    module = SGEReward(sensor_key="accel")
    module.reset(0)
    with pytest.raises(InputError, match="accel"):
        module.compute(sensor_batch(np.zeros((1, 1, N)), [[{"sensor": 1}]], with_sensors=False))
    with pytest.raises(InputError, match="finite"):
        module.compute(sensor_batch(np.full((1, 1, N), np.nan)))


def test_envs_are_independent_and_n_envs_inferred() -> None:
    rng = np.random.default_rng(2)
    psis = rng.uniform(-3, 3, size=(4, 2, N))
    joint = SGEReward()
    joint.reset(0)
    out = np.vstack([joint.compute(sensor_batch(psis[t : t + 1])) for t in range(4)])
    assert len(joint.evaluators) == 2
    for e in range(2):
        alone = SGEReward()
        alone.reset(0)
        solo = [alone.compute(sensor_batch(psis[t : t + 1, e : e + 1]))[0, 0] for t in range(4)]
        np.testing.assert_array_equal(out[:, e], solo)
    # a multi-step batch is the same as its steps one by one
    multi = SGEReward()
    multi.reset(0)
    np.testing.assert_array_equal(multi.compute(sensor_batch(psis)), out)


def test_n_envs_from_reset_and_mismatch() -> None:
    module = SGEReward()
    module.reset(0, n_envs=3)
    assert len(module.evaluators) == 3
    with pytest.raises(InputError, match="n_envs"):
        module.compute(sensor_batch(np.zeros((1, 2, N))))


def test_compute_consumes_the_stream_update_learns_nothing() -> None:
    rng = np.random.default_rng(3)
    batch = sensor_batch(2.5 * rng.uniform(-1, 1, size=(1, 1, N)))
    module = SGEReward()
    module.reset(0)
    first = module.compute(batch)[0, 0]
    state = copy.deepcopy(module.state_dict()["module"])
    module.update(batch)
    after = module.state_dict()["module"]
    np.testing.assert_array_equal(state["evaluators"][0]["state"], after["evaluators"][0]["state"])
    second = module.compute(batch)[0, 0]
    assert first != second  # the stream (habituation, error window) moved on


def test_predictor_object_is_copied_per_env() -> None:
    user = LastValuePredictor()
    module = SGEReward(predictor=user)
    module.reset(0, n_envs=2)
    module.compute(sensor_batch(np.ones((1, 2, 10))))
    assert user.predict_next() == 0.0  # the user's object is untouched
    p0, p1 = (ev.predictor for ev in module.evaluators)
    assert p0 is not p1 and p0 is not user


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"method": "new"}, "method"),
        ({"predictor": "oracle"}, "predictor"),
        ({"predictor": object()}, "predictor"),
        ({"method": "prototype", "constants": ProposedConstants()}, "constants"),
        ({"sensor_key": 3}, "sensor_key"),
        ({"sensor_fn": "fn"}, "sensor_fn"),
    ],
)
def test_config_errors_name_the_field(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        SGEReward(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"method": "prototype"},
        {"method": "previous"},
        {"predictor": "last"},
        {"constants": ProposedConstants(pF=0.9)},
    ],
)
def test_each_argument_changes_the_reward(kwargs: dict[str, object]) -> None:
    psis = 2.5 * np.random.default_rng(4).uniform(-1, 1, size=(1, 1, N))
    base, other = SGEReward(), SGEReward(**kwargs)  # type: ignore[arg-type]
    base.reset(0)
    other.reset(0)
    assert base.compute(sensor_batch(psis)) != other.compute(sensor_batch(psis))


def test_sensor_key_and_fn_change_what_is_read() -> None:
    a, b = np.zeros(N), np.linspace(-3, 3, N)
    infos = [[{"sensor": a, "other": b}]]
    plain, keyed = SGEReward(), SGEReward(sensor_key="other")
    fn = SGEReward(sensor_fn=lambda obs, info: info["other"])
    for m in (plain, keyed, fn):
        m.reset(0)
    r_plain = plain.compute(sensor_batch(a[None, None], infos, False))
    assert keyed.compute(sensor_batch(a[None, None], infos, False)) != r_plain
    assert fn.compute(sensor_batch(a[None, None], infos, False)) != r_plain


# ---------------------------------------------------------------- properties

SLOW = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@settings(max_examples=40, deadline=None)
@given(
    method=st.sampled_from(["proposed", "prototype", "previous"]),
    seed=st.integers(0, 2**31 - 1),
    amplitude=st.floats(0.0, 50.0),
    n_inputs=st.integers(1, 120),
    n_actions=st.integers(1, 4),
)
def test_every_reward_lies_in_minus_one_one(
    method: str, seed: int, amplitude: float, n_inputs: int, n_actions: int
) -> None:
    rng = np.random.default_rng(seed)
    module = SGEReward(method)
    module.reset(seed)
    for _ in range(n_actions):
        psis = amplitude * rng.uniform(-1, 1, size=(1, 2, n_inputs))
        out = module.compute(sensor_batch(psis))
        assert np.all((out >= -1.0) & (out <= 1.0))
        for key in ("curiosity", "fear", "E"):
            vals = module.components[key]
            if method == "previous" and key != "E":
                continue
            assert np.all((vals >= 0.0) & (vals <= 1.0))


@SLOW
@given(seed=st.integers(0, 2**31 - 1), amplitude=st.floats(2.0, 9.5))
def test_noise_is_feared_more_than_a_learnable_signal_and_fear_does_not_habituate(
    seed: int, amplitude: float
) -> None:
    """Pure noise psi = A U (Eq. 19) against a slow sinusoid of the same amplitude.

    What holds (and is asserted): the fear index EF ("fear" component; low EF = strong
    fear) is lower on noise than on the learnable sinusoid, and on noise it stays at
    its level across actions: no drift between the first and last 5 of 20 actions.

    What was expected but does not happen with the paper's defaults: EF on noise
    does not *drop* over time. Across actions it is flat from the first action on
    (the SVR restarts every action and noise has nothing to learn); within an action
    it is lowest on the first ~10 inputs and rises slightly after (fear weakens a
    little) in most but not all seeds. Measured over 40 draws, A in [1, 9.5]:
    late-minus-early EF across actions in [-0.037, +0.049]; EF on inputs 30-99 minus
    inputs 0-9 in [-0.014, +0.079]; sinusoid-minus-noise EF >= 0.048 (A = 1.49), and
    >= 0.081 over 60 further draws with A in [2, 9.5].
    """
    rng = np.random.default_rng(seed)
    noise = run_actions(SGEReward(), amplitude * rng.uniform(-1, 1, size=(20, N)))
    phase = rng.uniform(0, 2 * np.pi)
    t = np.arange(5 * N).reshape(5, N)
    sine = run_actions(SGEReward(), amplitude * np.sin(2 * np.pi * t / 300 + phase))
    assert sine["fear"].mean() > noise["fear"][:5].mean() + 0.05
    assert abs(noise["fear"][15:].mean() - noise["fear"][:5].mean()) < 0.1


@SLOW
@given(
    amplitude=st.floats(0.5, 2.5),
    period=st.floats(100.0, 400.0),
    shift=st.floats(0.5, 1.5),
    sign=st.sampled_from([-1.0, 1.0]),
    switch=st.integers(40, 60),
    phase=st.floats(0.0, 2 * np.pi),
)
def test_curiosity_rises_at_a_change_then_falls_as_the_predictor_relearns(
    amplitude: float, period: float, shift: float, sign: float, switch: int, phase: float
) -> None:
    """A slow sinusoid the SVR follows, whose level jumps by ``shift`` mid-action.

    Curiosity EC (per input, from ``last_records``) jumps at the change and falls back
    within a few inputs as the predictor adapts. Measured over 200 draws: EC at the
    change minus the mean of the 10 inputs before >= 0.11; minus the mean of inputs
    change+3..change+9 >= 0.089.

    Without a change, a slow sinusoid gives no clear rise-then-fall over the action:
    EC stays in a band around 0.63-0.75 whose shape depends on the phase (the
    predictor restarts every action and follows the signal within a few inputs).
    """
    n = np.arange(N)
    psis = amplitude * np.sin(2 * np.pi * n / period + phase) + np.where(
        n >= switch, sign * shift, 0.0
    )
    module = SGEReward()
    module.reset(0)
    module.compute(sensor_batch(psis[None, None]))
    EC = module.last_records[0].EC
    spike = EC[switch]
    assert spike > EC[switch - 10 : switch].mean() + 0.05
    assert EC[switch + 3 : switch + 10].mean() < spike - 0.05
