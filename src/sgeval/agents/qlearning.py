"""Tabular Q-learning with epsilon-greedy action selection (paper Section 4.2, Table 7)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sgeval._validation import check_input, check_int
from sgeval.agents.config import QLearningConfig
from sgeval.errors import ConfigError, InputError, describe

__all__ = ["MAX_TABLE_ENTRIES", "QLearningAgent"]

MAX_TABLE_ENTRIES = 100_000_000
"""The largest Q-table (``n_states * n_actions``) the agent allocates; larger is refused."""

_SMALL_ROW = 16  # up to this many actions a Q row is read as Python floats (faster)


class QLearningAgent:
    """Tabular Q-learning (Watkins) with an epsilon-greedy behaviour policy.

    Update, for a transition ``(s, a, r, s')``::

        target  = r                                  if the episode terminated at s'
                  r + gamma * max_a' Q(s', a')        otherwise (truncation included)
        Q(s, a) <- Q(s, a) + alpha * (target - Q(s, a))

    A truncated episode (the step limit) still bootstraps from ``s'``: only a true
    terminal state (the goal) has no future value.

    Action selection (:meth:`act`): draw ``u ~ U[0, 1)``; if ``u < epsilon`` take an
    action uniformly at random among all actions; otherwise take a greedy action,
    breaking ties uniformly at random among the actions sharing the maximum Q value
    (so an all-zero table does not always pick action 0). The random number draws, in
    order: one ``u`` per call, then one integer when exploring, or one integer when
    there is a tie among the greedy actions. :meth:`greedy` draws nothing and breaks
    ties by the lowest action index, so inspecting the policy never perturbs learning.

    Args:
        n_states: number of states, >= 1.
        n_actions: number of actions, >= 1.
        alpha, gamma, epsilon, q_init: the settings of
            :class:`~sgeval.agents.QLearningConfig`, which gives their defaults and
            checks (:meth:`from_config` takes a config instead).
        seed: seed of the agent's own random generator; ``None`` (with ``rng`` also
            ``None``) draws fresh entropy from the OS.
        rng: a ``numpy.random.Generator`` to use instead of ``seed`` (not both).

    Example:
        >>> agent = QLearningAgent(3, 2, alpha=0.5, gamma=0.9, seed=0)
        >>> agent.update(0, 1, 1.0, 1, terminated=False)  # the TD error
        1.0
        >>> float(agent.q[0, 1]), agent.greedy(0)
        (0.5, 1)
    """

    def __init__(
        self,
        n_states: int,
        n_actions: int,
        *,
        alpha: float = QLearningConfig.alpha,
        gamma: float = QLearningConfig.gamma,
        epsilon: float = QLearningConfig.epsilon,
        q_init: float = QLearningConfig.q_init,
        seed: int | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.n_states = check_int("n_states", n_states, minimum=1)
        self.n_actions = check_int("n_actions", n_actions, minimum=1)
        cfg = QLearningConfig(alpha=alpha, gamma=gamma, epsilon=epsilon, q_init=q_init)
        self.alpha, self.gamma, self.epsilon = cfg.alpha, cfg.gamma, cfg.epsilon
        self.q_init = cfg.q_init
        if seed is not None and rng is not None:
            raise ConfigError(f"pass seed or rng, not both; got seed={seed!r} and an rng")
        if seed is not None:
            check_int("seed", seed, minimum=0)
        if rng is not None and not isinstance(rng, np.random.Generator):
            raise ConfigError(f"rng must be a numpy.random.Generator, got {describe(rng)}")
        self.seed = seed
        self.rng = rng if rng is not None else np.random.default_rng(seed)
        if self.n_states * self.n_actions > MAX_TABLE_ENTRIES:
            raise ConfigError(
                f"n_states * n_actions must be <= {MAX_TABLE_ENTRIES:,} (a tabular Q of at "
                f"most 800 MB), got n_states={self.n_states!r} and n_actions={self.n_actions!r}"
            )
        self.q: NDArray[np.float64] = np.full((self.n_states, self.n_actions), self.q_init)

    @classmethod
    def from_config(
        cls,
        n_states: int,
        n_actions: int,
        config: QLearningConfig,
        *,
        seed: int | None = None,
        rng: np.random.Generator | None = None,
    ) -> QLearningAgent:
        """An agent with the settings of ``config`` (any config deriving from
        :class:`~sgeval.agents.QLearningConfig`)."""
        if not isinstance(config, QLearningConfig):
            raise ConfigError(f"config must be a QLearningConfig, got {describe(config)}")
        q = config.qlearning
        return cls(
            n_states,
            n_actions,
            alpha=q.alpha,
            gamma=q.gamma,
            epsilon=q.epsilon,
            q_init=q.q_init,
            seed=seed,
            rng=rng,
        )

    @property
    def config(self) -> QLearningConfig:
        """The agent's settings."""
        return QLearningConfig(
            alpha=self.alpha, gamma=self.gamma, epsilon=self.epsilon, q_init=self.q_init
        )

    # -- validation of per-call indices (cheap: called once per action) --------
    def _state(self, name: str, s: Any) -> int:
        return _index(name, s, self.n_states)

    def _action(self, a: Any) -> int:
        return _index("a", a, self.n_actions)

    # -- policy ----------------------------------------------------------------
    def act(self, s: Any) -> int:
        """Epsilon-greedy action in state ``s`` (random tie-breaking; see the class doc)."""
        si = self._state("s", s)
        if self.rng.random() < self.epsilon:
            return int(self.rng.integers(self.n_actions))
        if self.n_actions > _SMALL_ROW:
            row = self.q[si]
            best = np.flatnonzero(row == row.max()).tolist()
        else:
            # a short row is cheaper as Python floats (the same maximum and ties)
            values = self.q[si].tolist()
            top = max(values)
            best = [a for a, v in enumerate(values) if v == top]
        if len(best) == 1:
            return int(best[0])
        return int(best[self.rng.integers(len(best))])

    def greedy(self, s: Any) -> int:
        """Greedy action in state ``s``; ties go to the lowest action index (no randomness)."""
        return int(np.argmax(self.q[self._state("s", s)]))

    def value(self, s: Any) -> float:
        """``max_a Q(s, a)``."""
        return float(self.q[self._state("s", s)].max())

    # -- learning --------------------------------------------------------------
    def update(self, s: Any, a: Any, r: float, s_next: Any, terminated: bool) -> float:
        """One Q-learning update; returns the TD error ``target - Q(s, a)`` before the update.

        Args:
            s: state the action was taken in.
            a: the action.
            r: reward received (finite, within ``+-1e100``).
            s_next: the state reached.
            terminated: True when ``s_next`` is terminal (no bootstrap). Pass False for
                a truncated episode: the step limit is not a property of the state.
        """
        si, ai = self._state("s", s), self._action(a)
        sn = self._state("s_next", s_next)
        r = check_input("r", r)  # a real number within the bound keeps Q finite
        if not isinstance(terminated, bool | np.bool_):
            raise InputError(f"terminated must be a bool, got {describe(terminated)}")
        if terminated:
            target = r
        elif self.n_actions <= _SMALL_ROW:  # the same maximum, cheaper as Python floats
            target = r + self.gamma * max(self.q[sn].tolist())
        else:
            target = r + self.gamma * float(self.q[sn].max())
        td = target - float(self.q[si, ai])
        self.q[si, ai] += self.alpha * td
        return td

    # -- state -----------------------------------------------------------------
    def reset(self) -> None:
        """Set every Q entry back to ``q_init`` (the random generator keeps its state)."""
        self.q.fill(self.q_init)

    def state_dict(self) -> dict[str, Any]:
        """The Q table (a copy), the generator's state and the hyper-parameters."""
        return {
            "n_states": self.n_states,
            "n_actions": self.n_actions,
            **{f.name: getattr(self, f.name) for f in fields(QLearningConfig)},
            "q": self.q.copy(),
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`state_dict` taken from an agent of the same shape.

        Raises:
            ConfigError: the shape or a hyper-parameter differs.
        """
        scalars = ("n_states", "n_actions", *(f.name for f in fields(QLearningConfig)))
        keys = (*scalars, "q", "rng")
        if not isinstance(state, Mapping) or set(state) != set(keys):
            raise ConfigError(
                f"state_dict must be a dict with the keys {keys}, got {describe(state)}"
            )
        for key in scalars:
            value = state[key]
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or value != getattr(self, key)
            ):
                raise ConfigError(
                    f"state_dict[{key!r}] must be {getattr(self, key)!r}, got {describe(value)}"
                )
        try:
            q = np.array(state["q"], dtype=np.float64)  # a copy
        except (TypeError, ValueError, OverflowError) as exc:
            raise ConfigError(
                f"state_dict['q'] must be numeric, got {describe(state['q'])}"
            ) from exc
        if q.shape != self.q.shape or not np.all(np.isfinite(q)):
            raise ConfigError(
                f"state_dict['q'] must be finite with shape {self.q.shape}, got {describe(q)}"
            )
        rng = np.random.Generator(type(self.rng.bit_generator)())
        try:
            rng.bit_generator.state = state["rng"]
        except (TypeError, ValueError, KeyError, IndexError, OverflowError) as exc:
            raise ConfigError(
                f"state_dict['rng'] is not a {type(self.rng.bit_generator).__name__} state"
            ) from exc
        self.q = q
        self.rng.bit_generator.state = rng.bit_generator.state

    def __repr__(self) -> str:
        return (
            f"QLearningAgent(n_states={self.n_states}, n_actions={self.n_actions}, "
            f"alpha={self.alpha}, gamma={self.gamma}, epsilon={self.epsilon}, "
            f"q_init={self.q_init}, seed={self.seed})"
        )


def _index(name: str, value: Any, size: int) -> int:
    """``value`` as an index into ``size`` entries: an integer (not a bool) in
    ``[0, size)``, else an :class:`~sgeval.errors.InputError` naming ``name``."""
    if (type(value) is int or type(value) is np.int64) and 0 <= value < size:
        return int(value)  # the common case, as the full test below decides it
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or not 0 <= value < size:
        raise InputError(f"{name} must be an integer in [0, {size}), got {describe(value)}")
    return int(value)
