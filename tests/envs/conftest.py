"""Shared helpers of the environment tests."""

from __future__ import annotations

import re
import warnings
from collections.abc import Callable, Iterable
from typing import Any

import pytest
from gymnasium.utils.env_checker import check_env

# Warnings check_env may legitimately give: an env built without gymnasium.make has no
# spec (so alternative render modes are not re-made), and the noisy-TV features are an
# unbounded Box by design.
NO_SPEC = r"Not able to test alternative render modes"
BOX_INF = r"A Box observation space (minimum|maximum) value is"


@pytest.fixture
def check_env_clean() -> Callable[..., None]:
    """Run gymnasium's check_env and fail on any warning not matching ``allowed``."""

    def run(env: Any, allowed: Iterable[str] = ()) -> None:
        patterns = [re.compile(p) for p in (NO_SPEC, *allowed)]
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env)
        unexpected = [
            str(w.message) for w in caught if not any(p.search(str(w.message)) for p in patterns)
        ]
        assert unexpected == []

    return run
