"""Tests of the tabular Q-learning agent."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sgeval.agents import QLearningAgent
from sgeval.errors import ConfigError, InputError


def test_defaults_are_table_7() -> None:
    agent = QLearningAgent(5, 4, seed=0)
    assert (agent.alpha, agent.gamma, agent.epsilon, agent.q_init) == (0.3, 0.9, 0.01, 0.0)
    assert agent.q.shape == (5, 4)
    assert np.all(agent.q == 0.0)


def test_update_known_answer_bootstraps() -> None:
    agent = QLearningAgent(2, 2, alpha=0.5, gamma=0.9, seed=0)
    agent.q[0] = [0.0, 2.0]
    agent.q[1] = [4.0, 1.0]
    td = agent.update(0, 1, 1.0, 1, terminated=False)
    # target = 1 + 0.9 * max(4, 1) = 4.6; Q(0,1) = 2 + 0.5 * (4.6 - 2) = 3.3
    assert td == pytest.approx(2.6)
    assert agent.q[0, 1] == pytest.approx(3.3)
    assert agent.q[0, 0] == 0.0 and list(agent.q[1]) == [4.0, 1.0]


def test_termination_does_not_bootstrap() -> None:
    agent = QLearningAgent(2, 2, alpha=0.5, gamma=0.9, seed=0)
    agent.q[1] = [10.0, 10.0]
    agent.update(0, 0, 2.0, 1, terminated=True)
    assert agent.q[0, 0] == pytest.approx(1.0)  # 0 + 0.5 * (2 - 0)


def test_truncation_bootstraps() -> None:
    """A step-limit truncation is passed as terminated=False and keeps the future value."""
    a = QLearningAgent(2, 2, alpha=1.0, gamma=0.5, seed=0)
    a.q[1] = [6.0, 0.0]
    a.update(0, 0, -1.0, 1, terminated=False)  # the last action of a truncated trial
    assert a.q[0, 0] == pytest.approx(-1.0 + 0.5 * 6.0)


def test_ties_broken_at_random_among_greedy_actions() -> None:
    agent = QLearningAgent(1, 4, epsilon=0.0, seed=1)
    counts = np.bincount([agent.act(0) for _ in range(4000)], minlength=4)
    assert np.all(counts > 850), counts  # about 1000 each
    agent.q[0] = [0.0, 1.0, 1.0, 0.0]
    picks = {agent.act(0) for _ in range(200)}
    assert picks == {1, 2}
    agent.q[0] = [0.0, 0.0, 3.0, 0.0]
    assert {agent.act(0) for _ in range(200)} == {2}


def test_epsilon_explores_all_actions() -> None:
    agent = QLearningAgent(1, 3, epsilon=1.0, seed=2)
    agent.q[0] = [5.0, 0.0, 0.0]
    counts = np.bincount([agent.act(0) for _ in range(3000)], minlength=3)
    assert np.all(counts > 850), counts


def test_greedy_is_deterministic_and_draws_nothing() -> None:
    agent = QLearningAgent(1, 4, epsilon=0.5, seed=3)
    before = agent.rng.bit_generator.state
    assert agent.greedy(0) == 0  # all tied: the lowest index
    agent.q[0, 3] = 1.0
    assert agent.greedy(0) == 3
    assert agent.value(0) == 1.0
    assert agent.rng.bit_generator.state == before


def test_same_seed_same_actions_and_seed_equals_rng() -> None:
    def run(agent: QLearningAgent) -> list[int]:
        out = []
        for t in range(300):
            a = agent.act(t % 5)
            agent.update(t % 5, a, float(a) - 1.5, (t + 1) % 5, terminated=False)
            out.append(a)
        return out

    kw = {"epsilon": 0.2}
    first = run(QLearningAgent(5, 4, seed=7, **kw))
    assert first == run(QLearningAgent(5, 4, seed=7, **kw))
    assert first == run(QLearningAgent(5, 4, rng=np.random.default_rng(7), **kw))
    assert first != run(QLearningAgent(5, 4, seed=8, **kw))


def test_state_dict_round_trip() -> None:
    a = QLearningAgent(4, 3, epsilon=0.3, seed=5)
    for t in range(50):
        a.update(t % 4, a.act(t % 4), 1.0, (t + 1) % 4, terminated=t % 7 == 0)
    b = QLearningAgent(4, 3, epsilon=0.3, seed=99)
    b.load_state_dict(a.state_dict())
    np.testing.assert_array_equal(a.q, b.q)
    assert [a.act(1) for _ in range(50)] == [b.act(1) for _ in range(50)]
    sd = a.state_dict()
    sd["q"][0, 0] = 123.0  # a copy: the agent is unchanged
    assert a.q[0, 0] != 123.0


@pytest.mark.parametrize(
    ("key", "value"),
    [("alpha", 0.5), ("gamma", 0.5), ("epsilon", 0.5), ("q_init", 1.0), ("n_actions", 4)],
)
def test_load_state_dict_refuses_other_settings(key: str, value: float) -> None:
    a = QLearningAgent(4, 3, seed=0)
    sd = a.state_dict()
    sd[key] = value
    with pytest.raises(ConfigError, match=key):
        QLearningAgent(4, 3, seed=0).load_state_dict(sd)


def test_reset_restores_q_init() -> None:
    a = QLearningAgent(2, 2, q_init=1.5, seed=0)
    a.update(0, 0, 10.0, 1, terminated=True)
    a.reset()
    assert np.all(a.q == 1.5)


# -- every constructor argument changes the behaviour ---------------------------------------
def test_alpha_changes_step_size() -> None:
    q = []
    for alpha in (0.1, 0.9):
        a = QLearningAgent(2, 2, alpha=alpha, seed=0)
        a.update(0, 0, 1.0, 1, terminated=True)
        q.append(a.q[0, 0])
    assert q == pytest.approx([0.1, 0.9])


def test_gamma_changes_bootstrap() -> None:
    q = []
    for gamma in (0.0, 1.0):
        a = QLearningAgent(2, 2, alpha=1.0, gamma=gamma, seed=0)
        a.q[1, 0] = 3.0
        a.update(0, 0, 0.0, 1, terminated=False)
        q.append(a.q[0, 0])
    assert q == [0.0, 3.0]


def test_epsilon_changes_exploration() -> None:
    def off_greedy(eps: float) -> int:
        a = QLearningAgent(1, 2, epsilon=eps, seed=0)
        a.q[0] = [1.0, 0.0]
        return sum(a.act(0) for _ in range(1000))

    assert off_greedy(0.0) == 0
    assert 150 < off_greedy(0.4) < 250  # about eps / 2 of the draws


def test_q_init_n_states_n_actions_and_seed_change_behaviour() -> None:
    assert QLearningAgent(3, 2, q_init=2.0, seed=0).value(1) == 2.0
    assert QLearningAgent(3, 2, seed=0).q.shape == (3, 2)
    assert QLearningAgent(7, 5, seed=0).q.shape == (7, 5)
    first_acts = {QLearningAgent(1, 4, epsilon=0.0, seed=s).act(0) for s in range(20)}
    assert len(first_acts) > 1  # different seeds break the all-zero tie differently


@given(
    q0=st.floats(-100, 100),
    r=st.floats(-100, 100),
    alpha=st.floats(0.01, 1.0),
)
def test_terminal_update_moves_towards_reward(q0: float, r: float, alpha: float) -> None:
    a = QLearningAgent(2, 1, alpha=alpha, seed=0)
    a.q[0, 0] = q0
    a.update(0, 0, r, 1, terminated=True)
    assert a.q[0, 0] - r == pytest.approx((1 - alpha) * (q0 - r), abs=1e-9)


def _reference_act(agent: QLearningAgent, s: int) -> int:
    """The policy as NumPy states it: the draws and the ties of the class docstring."""
    row = agent.q[s]
    if agent.rng.random() < agent.epsilon:
        return int(agent.rng.integers(agent.n_actions))
    best = np.flatnonzero(row == row.max())
    if best.shape[0] == 1:
        return int(best[0])
    return int(best[agent.rng.integers(best.shape[0])])


@given(
    n_actions=st.sampled_from([1, 2, 4, 16, 17, 40]),
    levels=st.lists(st.sampled_from([-1.0, -0.0, 0.0, 0.5, 2.0]), min_size=40, max_size=40),
    epsilon=st.sampled_from([0.0, 0.3]),
    seed=st.integers(0, 2**16),
)
def test_act_and_update_equal_the_numpy_reference(
    n_actions: int, levels: list[float], epsilon: float, seed: int
) -> None:
    # Rows of up to 16 actions are read as Python floats, longer ones with NumPy; either
    # way the action, the draws (the generator's state after) and the TD error must be
    # those of the NumPy statement, ties and signed zeros included.
    q = np.resize(np.array(levels), (3, n_actions))  # the levels, repeated as needed
    agents = [QLearningAgent(3, n_actions, epsilon=epsilon, seed=seed) for _ in range(2)]
    for agent in agents:
        agent.q[:] = q
    fast, ref = agents
    for s in (0, 1, 2, np.int64(1), 0, 2):
        assert fast.act(s) == _reference_act(ref, int(s))
        assert fast.rng.bit_generator.state == ref.rng.bit_generator.state
    for terminated in (False, True):
        td = fast.update(0, n_actions - 1, 0.25, np.int64(2), terminated=terminated)
        target = 0.25 if terminated else 0.25 + ref.gamma * float(ref.q[2].max())
        ref_td = target - float(ref.q[0, n_actions - 1])
        ref.q[0, n_actions - 1] += ref.alpha * ref_td
        assert td == ref_td
        assert fast.q.tobytes() == ref.q.tobytes()


# -- bad input -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"n_states": 0}, "n_states"),
        ({"n_states": 2.5}, "n_states"),
        ({"n_actions": 0}, "n_actions"),
        ({"alpha": 0.0}, "alpha"),
        ({"alpha": 1.5}, "alpha"),
        ({"gamma": -0.1}, "gamma"),
        ({"gamma": 1.1}, "gamma"),
        ({"epsilon": 2.0}, "epsilon"),
        ({"epsilon": float("nan")}, "epsilon"),
        ({"q_init": float("inf")}, "q_init"),
        ({"seed": -1}, "seed"),
        ({"seed": "a"}, "seed"),
        ({"rng": 3}, "rng"),
        ({"seed": 1, "rng": np.random.default_rng(1)}, "seed"),
    ],
)
def test_bad_constructor_arguments(kwargs: dict, field: str) -> None:
    base = {"n_states": 3, "n_actions": 2}
    base.update(kwargs)
    with pytest.raises(ConfigError, match=field):
        QLearningAgent(**base)


def test_bad_call_arguments() -> None:
    a = QLearningAgent(3, 2, seed=0)
    with pytest.raises(InputError, match="s must"):
        a.act(3)
    with pytest.raises(InputError, match="s must"):
        a.greedy(-1)
    with pytest.raises(InputError, match="s must"):
        a.act(True)
    with pytest.raises(InputError, match="a must"):
        a.update(0, 2, 0.0, 1, terminated=False)
    with pytest.raises(InputError, match="s_next"):
        a.update(0, 0, 0.0, 5, terminated=False)
    with pytest.raises(InputError, match="r must"):
        a.update(0, 0, float("nan"), 1, terminated=False)
    assert np.all(a.q == 0.0)  # nothing changed


def test_accepts_numpy_integers() -> None:
    a = QLearningAgent(3, 2, seed=0)
    a.update(np.int64(0), np.int64(1), 1.0, np.int64(2), terminated=False)
    assert a.act(np.int64(0)) in (0, 1)


def test_a_table_too_large_to_allocate_is_refused_before_allocating() -> None:
    # Found by the fuzz suite in a fresh clone: n_states = 2**63 reached numpy's allocator.
    from sgeval.agents.qlearning import MAX_TABLE_ENTRIES
    from sgeval.errors import ConfigError

    with pytest.raises(ConfigError, match="n_states \\* n_actions"):
        QLearningAgent(2**63, 4)
    with pytest.raises(ConfigError, match="n_actions=5"):
        QLearningAgent(MAX_TABLE_ENTRIES // 4, 5)
    assert QLearningAgent(1000, 4).q.shape == (1000, 4)


# -- QLearningConfig: the settings declared once ----------------------------------------------
def test_agent_defaults_and_checks_come_from_the_config() -> None:
    from sgeval.agents import QLearningConfig

    assert QLearningAgent(3, 2).config == QLearningConfig() == QLearningConfig(0.3, 0.9, 0.01, 0.0)
    with pytest.raises(ConfigError, match=r"alpha must lie in \(0.0, 1.0\], got 0"):
        QLearningAgent(3, 2, alpha=0)
    with pytest.raises(ConfigError, match="epsilon"):
        QLearningConfig(epsilon=1.5)


def test_every_caller_reuses_the_one_config() -> None:
    from sgeval.agents import QLearningConfig
    from sgeval.benchmark import NoisyTVConfig, VibrationGridBenchConfig
    from sgeval.paper import Table9Config

    own = QLearningConfig.parameter_constraints()
    for cls in (Table9Config, NoisyTVConfig, VibrationGridBenchConfig):
        assert issubclass(cls, QLearningConfig)
        for name in ("alpha", "gamma", "epsilon", "q_init"):
            assert cls.parameter_constraints()[name] is own[name], (cls, name)
            assert cls.field_docs()[name] == QLearningConfig.field_docs()[name]
    cfg = Table9Config(alpha=0.5, epsilon=0.2)
    assert cfg.qlearning == QLearningConfig(alpha=0.5, epsilon=0.2)
    agent = QLearningAgent.from_config(4, 2, cfg, seed=1)
    assert (agent.alpha, agent.epsilon, agent.gamma) == (0.5, 0.2, 0.9)
    params = NoisyTVConfig(q_init=1.0).unit_params("none", 0)
    assert params.qlearning == QLearningConfig(q_init=1.0)
    with pytest.raises(ConfigError, match="config"):
        QLearningAgent.from_config(4, 2, {"alpha": 0.5})  # type: ignore[arg-type]
