"""One torch thread for the integration tests: the tiny networks run several times
faster on a shared 2-core machine than with torch's default thread pool. Import
``one_torch_thread`` into a test module to use it (an autouse fixture)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest


@pytest.fixture(autouse=True)
def one_torch_thread() -> Iterator[None]:
    try:
        import torch
    except ImportError:
        yield
        return
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)
