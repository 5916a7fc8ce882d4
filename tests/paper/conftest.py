"""Fixtures of the experiment tests."""

from __future__ import annotations

import pytest

from _support.paper_configs import tiny5, tiny9
from sgeval.paper import Table5Config, Table9Config


@pytest.fixture
def cfg9() -> Table9Config:
    return tiny9()


@pytest.fixture
def cfg5() -> Table5Config:
    return tiny5()
