"""Learning agents used by the experiments."""

from sgeval.agents.qlearning import QLearningAgent

__all__ = ["QLearningAgent"]
