"""Suite-wide fixtures."""

from __future__ import annotations

import signal
from collections.abc import Iterator

import pytest


@pytest.fixture(autouse=True, scope="session")
def _sigint_not_ignored() -> Iterator[None]:
    """The Ctrl-C and kill tests press Ctrl-C as a terminal does. A suite started as a
    background job (``make test &`` in a shell without job control, or under ``nohup``)
    inherits SIGINT *ignored*, and so would every command those tests start, which then
    rightly ignores the press. Give the test process a handler instead: a handler, unlike
    ``SIG_IGN``, is reset to the default in every program it starts."""
    previous = signal.getsignal(signal.SIGINT)
    if previous is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    if previous is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
