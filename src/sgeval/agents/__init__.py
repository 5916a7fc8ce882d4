"""sgeval.agents."""
