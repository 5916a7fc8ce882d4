"""sgeval.cli."""
