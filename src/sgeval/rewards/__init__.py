"""sgeval.rewards."""
