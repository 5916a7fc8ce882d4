"""Helpers shared by the test packages (importable because ``tests`` is on pytest's
``pythonpath``; the test files themselves are imported with ``--import-mode=importlib``)."""
