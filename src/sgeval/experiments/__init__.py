"""sgeval.experiments."""
