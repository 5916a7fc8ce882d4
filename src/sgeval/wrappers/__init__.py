"""sgeval.wrappers."""
