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

from sgeval._validation import check_choice
from sgeval.errors import ConfigError, describe
from sgeval.rewards.base import check_state_keys

__all__ = [
    "ENCODERS",
    "build_encoder",
    "build_mlp",
    "build_nature_cnn",
    "check_encoder",
    "clone_state",
    "deterministic",
    "image_layout",
    "import_torch",
    "load_torch_state",
]

#: Encoder kinds of ICM and RND: an MLP on the flat features or the Nature CNN.
ENCODERS = ("mlp", "cnn")

#: Smallest image side the Nature CNN accepts (8x8 stride 4, 4x4 stride 2, 3x3 stride 1).
CNN_MIN_SIDE = 36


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


def load_torch_state(field: str, obj: Any, state: Any) -> None:
    """Load ``state`` into ``obj`` (a torch module or optimizer) from a deep copy.

    The copy keeps ``obj`` from sharing tensors with the caller's dict (an optimizer
    would otherwise update them in place). ``state`` must have the keys of
    ``obj.state_dict()``, tensors where it has tensors (of the same shape), and
    dicts and lists where it has them.

    Raises:
        ConfigError: naming ``field`` (and the key) when ``state`` does not fit.
    """
    torch = import_torch()
    reference = obj.state_dict()
    check_state_keys(field, state, tuple(reference))
    for key, ref in reference.items():
        value, name = state[key], f"{field}[{key!r}]"
        if isinstance(ref, torch.Tensor):
            if not isinstance(value, torch.Tensor) or value.shape != ref.shape:
                raise ConfigError(
                    f"{name} must be a tensor of shape {tuple(ref.shape)}, got {describe(value)}"
                )
        elif isinstance(ref, Mapping) != isinstance(value, Mapping) or isinstance(
            ref, list | tuple
        ) != isinstance(value, list | tuple):
            raise ConfigError(f"{name} must be a {type(ref).__name__}, got {describe(value)}")
    try:
        obj.load_state_dict(copy.deepcopy(dict(state)))
    except (KeyError, TypeError, ValueError, IndexError, RuntimeError) as exc:
        raise ConfigError(f"{field} is invalid: {type(exc).__name__}: {exc}") from exc


def _uniform_init(layer: Any, fan_in: int, generator: Any) -> None:
    torch = import_torch()
    bound = 1.0 / float(fan_in) ** 0.5
    with torch.no_grad():
        torch.nn.init.uniform_(layer.weight, -bound, bound, generator=generator)
        torch.nn.init.uniform_(layer.bias, -bound, bound, generator=generator)


def image_layout(obs_shape: tuple[int, ...]) -> tuple[int, int, int, bool]:
    """``(channels, height, width, channels_last)`` of an image observation shape.

    ``(H, W, C)`` with ``C <= 4`` is channels-last (Gymnasium's convention), ``(C, H, W)``
    with ``C <= 4`` channels-first.

    Raises:
        ConfigError: if the shape is not such an image, or is smaller than 36x36 (what
            the Nature CNN's strides need).
    """
    if len(obs_shape) != 3 or min(obs_shape[-1], obs_shape[0]) > 4:
        raise ConfigError(
            f"encoder='cnn' needs image observations of shape (H, W, C) or (C, H, W) with "
            f"C <= 4, got shape {obs_shape}; use encoder='mlp'"
        )
    channels_last = obs_shape[-1] <= 4
    c, h, w = (obs_shape[2], obs_shape[0], obs_shape[1]) if channels_last else tuple(obs_shape)
    if min(h, w) < CNN_MIN_SIDE:
        raise ConfigError(
            f"encoder='cnn' (the Nature CNN) needs images of at least {CNN_MIN_SIDE}x"
            f"{CNN_MIN_SIDE} pixels, got {h}x{w}; use encoder='mlp' for small images "
            f"(e.g. MiniGrid's 7x7 symbolic view), or render pixels "
            f"(minigrid.wrappers.RGBImgPartialObsWrapper)"
        )
    return c, h, w, channels_last


def check_encoder(encoder: Any, obs_encoder: Any, obs_shape: tuple[int, ...]) -> str:
    """Validate the ``encoder`` argument of ICM and RND (one of :data:`ENCODERS`).

    Raises:
        ConfigError: for another value, or ``"cnn"`` with an ``obs_encoder`` (the CNN
            reads the raw image) or on observations that are no image
            (:func:`image_layout`).
    """
    kind = check_choice("encoder", encoder, ENCODERS)
    if kind == "cnn":
        if obs_encoder is not None:
            raise ConfigError("encoder='cnn' reads the raw image: it cannot take obs_encoder")
        image_layout(obs_shape)
    return kind


def build_nature_cnn(obs_shape: tuple[int, ...], head: list[int], generator: Any) -> Any:
    """The Nature-DQN convolutional torso (Mnih et al. 2015) with an MLP head.

    Input: flat float32 features ``(N, prod(obs_shape))`` (as :class:`ObsEncoder` gives
    them), reshaped to the image and moved to channels-first. Torso: conv 32 8x8
    stride 4, conv 64 4x4 stride 2, conv 64 3x3 stride 1, ReLU after each, flattened;
    then ``build_mlp([n_flat, *head])``. Weights drawn as in :func:`build_mlp` from
    ``generator`` only.
    """
    torch = import_torch()
    nn = torch.nn
    c, h, w, channels_last = image_layout(tuple(obs_shape))

    class ToImage(nn.Module):  # type: ignore[name-defined]
        def forward(self, x: Any) -> Any:
            if channels_last:
                return x.reshape(-1, h, w, c).permute(0, 3, 1, 2)
            return x.reshape(-1, c, h, w)

    layers: list[Any] = [ToImage()]
    side_h, side_w, in_ch = h, w, c
    for out_ch, k, stride in ((32, 8, 4), (64, 4, 2), (64, 3, 1)):
        conv = nn.utils.skip_init(nn.Conv2d, in_ch, out_ch, k, stride=stride, dtype=torch.float32)
        _uniform_init(conv, in_ch * k * k, generator)
        layers += [conv, nn.ReLU()]
        side_h, side_w, in_ch = (side_h - k) // stride + 1, (side_w - k) // stride + 1, out_ch
    layers.append(nn.Flatten())
    layers.append(build_mlp([in_ch * side_h * side_w, *head], generator))
    return nn.Sequential(*layers)


def build_encoder(
    kind: str, obs_shape: tuple[int, ...], in_dim: int, sizes: list[int], generator: Any
) -> Any:
    """``build_mlp([in_dim, *sizes])`` for ``kind="mlp"``, else the Nature CNN on
    ``obs_shape`` with ``sizes[-1]`` outputs after a head of ``sizes`` minus its first
    hidden layer (the CNN torso replaces it)."""
    if kind == "mlp":
        return build_mlp([in_dim, *sizes], generator)
    return build_nature_cnn(obs_shape, sizes[1:] if len(sizes) > 1 else sizes, generator)
