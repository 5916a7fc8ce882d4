"""Lazy torch import and the small pieces the torch-based modules share.

Nothing here imports torch at module import time, so ``import sgeval.rewards``
works without torch installed.
"""

from __future__ import annotations

import contextlib
import copy
import importlib
import itertools
from collections.abc import Iterator, Mapping
from typing import Any

__all__ = ["build_mlp", "clone_state", "deterministic", "import_torch"]


def import_torch() -> Any:
    """Return the ``torch`` module, or raise an ImportError that says how to get it."""
    try:
        return importlib.import_module("torch")
    except ImportError as exc:
        raise ImportError(
            "this intrinsic reward needs PyTorch; install it with `pip install sgeval[torch]`"
        ) from exc


@contextlib.contextmanager
def deterministic() -> Iterator[Any]:
    """Run torch with deterministic algorithms, restoring the caller's setting after.

    Yields the torch module.
    """
    torch = import_torch()
    previous = torch.are_deterministic_algorithms_enabled()
    previous_warn = torch.is_deterministic_algorithms_warn_only_enabled()
    torch.use_deterministic_algorithms(True)
    try:
        yield torch
    finally:
        torch.use_deterministic_algorithms(previous, warn_only=previous_warn)


def build_mlp(sizes: list[int], generator: Any, *, final_activation: bool = False) -> Any:
    """A float32 CPU MLP ``sizes[0] -> ... -> sizes[-1]`` with ReLU between layers.

    Weights and biases are drawn from ``U(-1/sqrt(fan_in), 1/sqrt(fan_in))`` with
    ``generator`` only (the layers are created uninitialised, so torch's global RNG is
    never touched).
    """
    torch = import_torch()
    nn = torch.nn
    layers: list[Any] = []
    for i, (fan_in, fan_out) in enumerate(itertools.pairwise(sizes)):
        layer = nn.utils.skip_init(nn.Linear, fan_in, fan_out, dtype=torch.float32)
        bound = 1.0 / float(fan_in) ** 0.5
        with torch.no_grad():
            nn.init.uniform_(layer.weight, -bound, bound, generator=generator)
            nn.init.uniform_(layer.bias, -bound, bound, generator=generator)
        layers.append(layer)
        if i < len(sizes) - 2 or final_activation:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


def clone_state(state: Mapping[str, Any]) -> dict[str, Any]:
    """Deep copy of a torch ``state_dict`` (tensors cloned, so later training leaves it)."""
    return copy.deepcopy(dict(state))
