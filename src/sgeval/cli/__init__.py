"""The ``sgeval`` command line (:func:`sgeval.cli.main.main`)."""

from sgeval.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
