"""Count-based exploration bonus ``1 / sqrt(n(s))`` over a table of visit counts."""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping
from typing import Any, ClassVar, Unpack

import numpy as np
from numpy.typing import NDArray

from sgeval.errors import ConfigError, InputError, describe
from sgeval.rewards.base import IntrinsicReward, RewardOptions, TransitionBatch, check_state_keys

__all__ = ["CountReward", "default_key"]


def default_key(obs: Any) -> Hashable:
    """The table key of one observation: an int for a scalar integer observation
    (Discrete), else the tuple of the array's values (flattened)."""
    arr = np.asarray(obs)
    if arr.ndim == 0 and np.issubdtype(arr.dtype, np.integer):
        return int(arr)
    return tuple(arr.ravel().tolist())


class CountReward(IntrinsicReward):
    """Bonus ``1 / sqrt(n(s'))`` for reaching state ``s'`` (the transition's ``next_obs``).

    When counting happens: :meth:`update` increments the counts of the batch's
    ``next_obs``; :meth:`compute` does not change them and returns
    ``1 / sqrt(n + 1)``, ``n`` being the count from earlier updates, so the count
    includes the current visit and a never-seen state gives 1. Two visits to the
    same new state within one batch therefore both get 1.

    Component: ``"count"``, the count ``n + 1`` used for each transition.

    Example:
        >>> m = CountReward()
        >>> m.reset(0)
        >>> b = TransitionBatch.from_single(0, 1, 3)  # obs 0, action 1, next obs 3
        >>> float(m.compute(b)[0, 0])
        1.0
        >>> m.update(b)
        >>> round(float(m.compute(b)[0, 0]), 4)
        0.7071

    Args:
        key: maps one observation to a hashable table key (default
            :func:`default_key`; with it a non-finite ``next_obs`` raises
            :class:`~sgeval.errors.InputError`, as NaN never equals itself).
        weight, decay, normalize: see :class:`~sgeval.rewards.base.IntrinsicReward`.
    """

    name: ClassVar[str] = "count"
    component_names: ClassVar[tuple[str, ...]] = ("count",)

    def __init__(
        self,
        *,
        key: Callable[[Any], Hashable] | None = None,
        **options: Unpack[RewardOptions],
    ) -> None:
        super().__init__(**options)
        if key is not None and not callable(key):
            raise ConfigError(f"key must be callable, got {describe(key)}")
        self.key = key
        self._counts: dict[Hashable, int] = {}

    @property
    def counts(self) -> dict[Hashable, int]:
        """A copy of the visit table ``key -> count``."""
        return dict(self._counts)

    def _key(self, obs: Any) -> Hashable:
        if self.key is None:
            arr = np.asarray(obs)
            # NaN != NaN: a NaN state would never match its own count
            if arr.dtype.kind in "fc" and not np.all(np.isfinite(arr)):
                raise InputError(f"next_obs must be finite for the default key, got {obs!r:.80}")
        key = (self.key or default_key)(obs)
        try:
            hash(key)
        except TypeError as exc:
            raise InputError(f"key(obs) must be hashable, got {describe(key)}") from exc
        return key

    def _reset(self, seed: int) -> None:
        self._counts = {}

    def _compute(
        self, batch: TransitionBatch
    ) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]]]:
        n = np.ones((batch.n_steps, batch.n_envs), dtype=np.float64)
        valid = batch.valid_mask
        for t in range(batch.n_steps):
            for e in range(batch.n_envs):
                if valid[t, e]:
                    n[t, e] += self._counts.get(self._key(batch.next_obs[t, e]), 0)
        return 1.0 / np.sqrt(n), {"count": n}

    def _update(self, batch: TransitionBatch) -> None:
        valid = batch.valid_mask
        keys = [  # all keys first, so a rejected batch counts nothing
            self._key(batch.next_obs[t, e])
            for t in range(batch.n_steps)
            for e in range(batch.n_envs)
            if valid[t, e]
        ]
        for k in keys:
            self._counts[k] = self._counts.get(k, 0) + 1

    def _state_dict(self) -> dict[str, Any]:
        return {"counts": list(self._counts.items())}

    def _load_state_dict(self, state: Mapping[str, Any]) -> None:
        check_state_keys("state['module']", state, ("counts",))
        if not isinstance(state["counts"], list | tuple):
            raise ConfigError(
                f"state['module'] must be {{'counts': [(key, n), ...]}}, got {state!r:.80}"
            )
        counts: dict[Hashable, int] = {}
        for item in state["counts"]:
            if not isinstance(item, list | tuple) or len(item) != 2:
                raise ConfigError(f"state counts must be (key, count) pairs, got {item!r:.80}")
            k, v = item
            try:
                hash(k)
            except TypeError as exc:
                raise ConfigError(f"state counts key {k!r:.80} is not hashable") from exc
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 0:
                raise ConfigError(
                    f"state counts must be integers >= 0, got {v!r:.80} for key {k!r:.80}"
                )
            counts[k] = int(v)
        self._counts = counts
