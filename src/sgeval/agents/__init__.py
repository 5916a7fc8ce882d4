"""Learning agents used by the experiments, and their settings."""

from sgeval.agents.config import QLearningConfig
from sgeval.agents.qlearning import QLearningAgent

__all__ = ["QLearningAgent", "QLearningConfig"]
