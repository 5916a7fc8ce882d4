"""The Q-learning settings, declared once: :class:`QLearningConfig`."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import ClassVar

from sgeval._config import ConfigBase, Constraints, Interval, setting

__all__ = ["QLearningConfig"]


@dataclass(frozen=True)
class QLearningConfig(ConfigBase):
    """Tabular Q-learning settings (paper Table 7).

    :class:`~sgeval.agents.QLearningAgent` takes its defaults and its checks from here;
    the experiment and benchmark configs derive from it, so each holds these four
    fields under the same names, with the same defaults, checks and documentation.

    Example:
        >>> QLearningConfig(alpha=0.5).qlearning
        QLearningConfig(alpha=0.5, gamma=0.9, epsilon=0.01, q_init=0.0)
    """

    _parameter_constraints: ClassVar[Constraints] = {
        "alpha": [Interval(float, 0, 1, closed="right")],
        "gamma": [Interval(float, 0, 1)],
        "epsilon": [Interval(float, 0, 1)],
        "q_init": [Interval(float, None, None)],
    }

    alpha: float = setting(0.3, "Q-learning rate, in (0, 1] (Table 7: 0.3).")
    gamma: float = setting(0.9, "Q-learning discount, in [0, 1] (Table 7: 0.9).")
    epsilon: float = setting(
        0.01, "Epsilon-greedy exploration probability, in [0, 1] (Table 7: 0.01)."
    )
    q_init: float = setting(
        0.0, "Initial Q value of every state-action pair (finite; not stated in the paper, 0)."
    )

    @property
    def qlearning(self) -> QLearningConfig:
        """These four settings alone, as a :class:`QLearningConfig` (for a config that
        derives from it and holds more)."""
        return QLearningConfig(**{f.name: getattr(self, f.name) for f in fields(QLearningConfig)})
