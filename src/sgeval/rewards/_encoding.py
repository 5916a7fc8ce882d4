"""Turn observations and actions of Gymnasium spaces into flat float vectors (NumPy only)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from sgeval._validation import check_int
from sgeval.errors import ConfigError, InputError, describe

__all__ = ["ActionEncoder", "ObsEncoder", "check_real"]


def check_real(field: str, values: NDArray[Any]) -> None:
    """Reject what a float cast would mangle: a non-real dtype (complex, str) or a
    NaN or infinity (which an integer cast turns into garbage, with a warning)."""
    if values.dtype.kind not in "biuf":
        raise InputError(f"{field} must be real numbers, got dtype {values.dtype}")
    if values.dtype.kind == "f" and not np.all(np.isfinite(values)):
        raise InputError(f"{field} must be finite")


class ObsEncoder:
    """Flat float32 features of observations from a Box or Discrete space.

    Box: flattened (``prod(shape)`` features); a uint8 Box with bounds 0..255 (an
    image) is scaled to ``[0, 1]``. Discrete: one-hot (``n`` features). A custom
    ``encoder`` (``(N, *obs_shape) -> (N, encoded_dim)``) replaces both.
    """

    def __init__(
        self,
        observation_space: Any,
        encoder: Callable[[NDArray[Any]], Any] | None = None,
        encoded_dim: int | None = None,
    ) -> None:
        if not isinstance(observation_space, spaces.Space):
            raise ConfigError(
                f"observation_space must be a gymnasium Space, got {describe(observation_space)}"
            )
        if encoder is not None and not callable(encoder):
            raise ConfigError(f"obs_encoder must be callable, got {describe(encoder)}")
        if (encoder is None) != (encoded_dim is None):
            raise ConfigError(
                "obs_encoder and encoded_dim must be given together, got "
                f"obs_encoder={describe(encoder)} and encoded_dim={encoded_dim!r}"
            )
        if encoder is None and not isinstance(observation_space, spaces.Box | spaces.Discrete):
            raise ConfigError(
                "observation_space must be a Box or Discrete space (or pass obs_encoder and "
                f"encoded_dim), got {observation_space!r}; for a Dict or Tuple space use "
                "sgeval.wrappers.module_observation_space(env.observation_space)"
            )
        self.space = observation_space
        self.encoder = encoder
        if encoded_dim is not None:
            self.dim = check_int("encoded_dim", encoded_dim, minimum=1)
        elif isinstance(observation_space, spaces.Discrete):
            self.dim = int(observation_space.n)
        else:
            self.dim = int(np.prod(observation_space.shape or (), dtype=np.int64))
        self.obs_shape: tuple[int, ...] = tuple(observation_space.shape or ())
        #: 1/255 for image observations (uint8 Box, bounds 0..255), else None.
        self.scale: float | None = None
        if (
            isinstance(observation_space, spaces.Box)
            and observation_space.dtype == np.uint8
            and np.all(observation_space.low == 0)
            and np.all(observation_space.high == 255)
        ):
            self.scale = 1.0 / 255.0

    def __call__(self, obs: NDArray[Any], field: str = "obs") -> NDArray[np.float32]:
        """Encode ``obs`` of shape ``(N, *obs_shape)`` into ``(N, dim)`` float32."""
        n = obs.shape[0]
        if self.encoder is not None:
            out = np.asarray(self.encoder(obs), dtype=np.float32)
            if out.shape != (n, self.dim):
                raise InputError(
                    f"obs_encoder must map {field} of shape {obs.shape} to shape "
                    f"({n}, {self.dim}), got shape {out.shape}"
                )
            return out
        if tuple(obs.shape[1:]) != self.obs_shape:
            raise InputError(
                f"{field} must have per-transition shape {self.obs_shape} from the observation "
                f"space, got {tuple(obs.shape[1:])}"
            )
        check_real(field, obs)
        if isinstance(self.space, spaces.Discrete):
            idx = obs.astype(np.int64) - int(self.space.start)
            if np.any(idx < 0) or np.any(idx >= self.dim) or np.any(idx != obs):
                raise InputError(f"{field} must hold values of {self.space!r}, got {obs!r}")
            out = np.zeros((n, self.dim), dtype=np.float32)
            out[np.arange(n), idx] = 1.0
            return out
        out = obs.reshape(n, -1).astype(np.float32)
        if self.scale is not None:
            out *= np.float32(self.scale)
        if not np.all(np.isfinite(out)):
            raise InputError(f"{field} must be finite")
        return out


class ActionEncoder:
    """Actions of a Discrete space (one-hot, cross-entropy target) or a Box space (flat)."""

    def __init__(self, action_space: Any) -> None:
        if not isinstance(action_space, spaces.Box | spaces.Discrete):
            raise ConfigError(
                f"action_space must be a Box or Discrete space, got {describe(action_space)}"
            )
        self.space = action_space
        self.discrete = isinstance(action_space, spaces.Discrete)
        self._start = 0
        if isinstance(action_space, spaces.Discrete):
            self.dim = int(action_space.n)
            self._start = int(action_space.start)
        else:
            self.dim = int(np.prod(action_space.shape, dtype=np.int64))
        self.action_shape: tuple[int, ...] = tuple(action_space.shape or ())

    def indices(self, actions: NDArray[Any]) -> NDArray[np.int64]:
        """Discrete actions ``(N,)`` as indices ``0..n-1``."""
        check_real("actions", actions)
        idx = actions.astype(np.int64) - self._start
        if (
            actions.ndim != 1
            or np.any(idx < 0)
            or np.any(idx >= self.dim)
            or np.any(idx != actions)
        ):
            raise InputError(f"actions must hold values of {self.space!r}, got {actions!r}")
        return idx

    def __call__(self, actions: NDArray[Any]) -> NDArray[np.float32]:
        """Encode ``actions`` of shape ``(N, *action_shape)`` into ``(N, dim)`` float32."""
        n = actions.shape[0]
        if tuple(actions.shape[1:]) != self.action_shape:
            raise InputError(
                f"actions must have per-transition shape {self.action_shape} from the action "
                f"space, got {tuple(actions.shape[1:])}"
            )
        check_real("actions", actions)
        if self.discrete:
            out = np.zeros((n, self.dim), dtype=np.float32)
            out[np.arange(n), self.indices(actions)] = 1.0
            return out
        out = actions.reshape(n, -1).astype(np.float32)
        if not np.all(np.isfinite(out)):
            raise InputError("actions must be finite")
        return out
