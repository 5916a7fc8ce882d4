"""The intrinsic-reward interface: :class:`TransitionBatch` and :class:`IntrinsicReward`.

Every module (SGE, ICM, RND, Count) takes the same batch of transitions with
leading shape ``(n_steps, n_envs)`` and returns an array of intrinsic rewards of
shape ``(n_steps, n_envs)``. The shape of the interface follows RLLTE's
``BaseReward`` (configuration in the constructor, ``compute`` and ``update`` on
batches), but nothing is built or drawn in the constructor: :meth:`reset` does
that from a seed.
"""

from __future__ import annotations

import abc
import copy
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sgeval._validation import check_finite_scalar, check_int, check_interval
from sgeval.errors import ConfigError, InputError, LifecycleError, SGEvalError, describe
from sgeval.rewards.moments import RunningMoments, moments_std, update_moments

__all__ = ["IntrinsicReward", "RewardOptions", "TransitionBatch", "check_state_keys", "draw_seed"]


def _as_float_array(name: str, value: Any) -> NDArray[np.float64]:
    arr = _as_array(name, value)
    if arr.dtype.kind not in "biuf":
        raise InputError(f"{name} must be real numbers, got {describe(value)} of dtype {arr.dtype}")
    return arr.astype(np.float64, copy=False)


def _as_array(name: str, value: Any) -> NDArray[Any]:
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested lists
        raise InputError(f"{name} must be array-like, got {describe(value)}") from exc
    if arr.dtype == object:
        raise InputError(f"{name} must be a numeric array, got {describe(value)}")
    return arr


@dataclass(frozen=True, eq=False)  # eq=False: arrays have no single truth value
class TransitionBatch:
    """A batch of transitions with leading shape ``(n_steps, n_envs)``.

    The arrays are stored as given (``np.asarray``, no copy), so do not modify them
    while the batch is in use.

    Attributes:
        obs: shape ``(n_steps, n_envs, *obs_shape)``, the observation before each action
            (``obs_shape`` is ``()`` for a Discrete observation).
        actions: shape ``(n_steps, n_envs, *action_shape)``.
        next_obs: same shape as ``obs``, the observation after each action.
        sensors: optional, shape ``(n_steps, n_envs, n_inputs)``: the sensor inputs that
            arrived during each action (used by SGE).
        infos: optional nested list ``infos[step][env]`` of info dicts.
        valid: optional bool array ``(n_steps, n_envs)``. ``False`` marks a placeholder
            (e.g. the autoreset step of a vector env) that every module skips: its intrinsic
            reward is 0, its components are NaN, and nothing learns from it. ``None``
            means every transition is real.
        env_next_obs: optional nested list ``env_next_obs[step][env]`` of the env's own
            next observations (e.g. a Dict), set by the wrappers when ``next_obs`` holds
            a flattened or placeholder form; read by ``SGEReward(sensor_fn=...)``.
    """

    obs: NDArray[Any]
    actions: NDArray[Any]
    next_obs: NDArray[Any]
    sensors: NDArray[np.float64] | None = None
    infos: Sequence[Sequence[Mapping[str, Any]]] | None = None
    valid: NDArray[np.bool_] | None = None
    env_next_obs: Sequence[Sequence[Any]] | None = None

    def __post_init__(self) -> None:
        obs = _as_array("obs", self.obs)
        if obs.ndim < 2:
            raise InputError(
                f"obs must have shape (n_steps, n_envs, *obs_shape), got shape {obs.shape}"
            )
        lead = obs.shape[:2]
        actions = _as_array("actions", self.actions)
        if actions.shape[:2] != lead or actions.ndim < 2:
            raise InputError(
                f"actions must have leading shape (n_steps, n_envs) = {lead}, "
                f"got shape {actions.shape}"
            )
        next_obs = _as_array("next_obs", self.next_obs)
        if next_obs.shape != obs.shape:
            raise InputError(
                f"next_obs must have the shape of obs {obs.shape}, got shape {next_obs.shape}"
            )
        object.__setattr__(self, "obs", obs)
        object.__setattr__(self, "actions", actions)
        object.__setattr__(self, "next_obs", next_obs)
        if self.sensors is not None:
            sensors = _as_float_array("sensors", self.sensors)
            if sensors.ndim != 3 or sensors.shape[:2] != lead:
                raise InputError(
                    f"sensors must have shape (n_steps, n_envs, n_inputs) with (n_steps, n_envs)"
                    f" = {lead}, got shape {sensors.shape}"
                )
            object.__setattr__(self, "sensors", sensors)
        if self.infos is not None:
            infos = self.infos
            if (
                isinstance(infos, Mapping)
                or not isinstance(infos, Sequence)
                or len(infos) != lead[0]
                or any(
                    isinstance(row, Mapping) or not isinstance(row, Sequence) or len(row) != lead[1]
                    for row in infos
                )
            ):
                raise InputError(
                    f"infos must be a nested list infos[step][env] of shape {lead}, "
                    f"got {describe(infos)}"
                )
            for row in infos:
                for info in row:
                    if not isinstance(info, Mapping):
                        raise InputError(f"infos must hold dicts, got an item {describe(info)}")
        if self.env_next_obs is not None and (
            not isinstance(self.env_next_obs, Sequence)
            or len(self.env_next_obs) != lead[0]
            or any(
                not isinstance(row, Sequence) or len(row) != lead[1] for row in self.env_next_obs
            )
        ):
            raise InputError(
                f"env_next_obs must be a nested list env_next_obs[step][env] of shape {lead}, "
                f"got {describe(self.env_next_obs)}"
            )
        if self.valid is not None:
            valid = _as_array("valid", self.valid)
            if valid.dtype != np.bool_ or valid.shape != lead:
                raise InputError(
                    f"valid must be a bool array of shape {lead}, got {describe(valid)}"
                    f" of dtype {valid.dtype}"
                )
            object.__setattr__(self, "valid", valid)

    @property
    def n_steps(self) -> int:
        """Number of time steps (first axis)."""
        return int(self.obs.shape[0])

    @property
    def n_envs(self) -> int:
        """Number of environments (second axis)."""
        return int(self.obs.shape[1])

    @property
    def obs_shape(self) -> tuple[int, ...]:
        """Shape of one observation."""
        return tuple(self.obs.shape[2:])

    @property
    def valid_mask(self) -> NDArray[np.bool_]:
        """``valid`` as an array, all ``True`` when ``valid`` is ``None``."""
        if self.valid is None:
            return np.ones((self.n_steps, self.n_envs), dtype=np.bool_)
        return self.valid

    def env_obs(self, step: int, env: int) -> Any:
        """The env's own next observation of one transition (``env_next_obs`` when
        given, else ``next_obs[step, env]``)."""
        if self.env_next_obs is None:
            return self.next_obs[step, env]
        return self.env_next_obs[step][env]

    def info(self, step: int, env: int) -> Mapping[str, Any]:
        """The info dict of one transition (an empty dict when ``infos`` is ``None``)."""
        if self.infos is None:
            return {}
        return self.infos[step][env]

    @classmethod
    def from_single(
        cls,
        obs: ArrayLike,
        action: ArrayLike,
        next_obs: ArrayLike,
        info: Mapping[str, Any] | None = None,
        sensors: ArrayLike | None = None,
        env_next_obs: Any = None,
    ) -> TransitionBatch:
        """One transition of one env: adds the two leading axes ``(1, 1)``.

        Args:
            obs: one observation, shape ``obs_shape``.
            action: one action, shape ``action_shape``.
            next_obs: the next observation, shape ``obs_shape``.
            info: the step's info dict (optional).
            sensors: the action's sensor inputs, shape ``(n_inputs,)`` (optional).
            env_next_obs: the env's own next observation when ``next_obs`` is a
                flattened form of it (optional).
        """
        sens = None
        if sensors is not None:
            sens_arr = _as_float_array("sensors", sensors)
            if sens_arr.ndim != 1:
                raise InputError(
                    f"sensors of one transition must have shape (n_inputs,), "
                    f"got shape {sens_arr.shape}"
                )
            sens = sens_arr[None, None]
        return cls(
            obs=_as_array("obs", obs)[None, None],
            actions=_as_array("actions", action)[None, None],
            next_obs=_as_array("next_obs", next_obs)[None, None],
            sensors=sens,
            infos=None if info is None else [[info]],
            env_next_obs=None if env_next_obs is None else [[env_next_obs]],
        )

    @classmethod
    def concatenate(cls, batches: Sequence[TransitionBatch]) -> TransitionBatch:
        """Join batches with the same ``n_envs`` along the step axis.

        ``sensors`` are joined when every batch has them with the same ``n_inputs``
        and dropped (``None``) otherwise; ``infos`` and ``env_next_obs`` are joined
        when every batch has them; ``valid`` is kept when any batch has it.
        """
        if len(batches) == 0:
            raise InputError("batches must hold at least one TransitionBatch, got none")
        if len(batches) == 1:
            return batches[0]
        sensors = None
        sens_list = [b.sensors for b in batches]
        if all(s is not None for s in sens_list):
            arrays = [s for s in sens_list if s is not None]
            if len({a.shape[2] for a in arrays}) == 1:
                sensors = np.concatenate(arrays, axis=0)
        infos = None
        if all(b.infos is not None for b in batches):
            infos = [list(row) for b in batches if b.infos is not None for row in b.infos]
        env_next_obs = None
        if all(b.env_next_obs is not None for b in batches):
            env_next_obs = [
                list(row) for b in batches if b.env_next_obs is not None for row in b.env_next_obs
            ]
        valid = None
        if any(b.valid is not None for b in batches):
            valid = np.concatenate([b.valid_mask for b in batches], axis=0)
        return cls(
            obs=np.concatenate([b.obs for b in batches], axis=0),
            actions=np.concatenate([b.actions for b in batches], axis=0),
            next_obs=np.concatenate([b.next_obs for b in batches], axis=0),
            sensors=sensors,
            infos=infos,
            valid=valid,
            env_next_obs=env_next_obs,
        )


def draw_seed(seed: int | None) -> int:
    """Validate ``seed`` (a non-negative int, or ``None`` for fresh OS entropy)."""
    if seed is None:
        return int(np.random.SeedSequence().generate_state(1, dtype=np.uint32)[0])
    return check_int("seed", seed, minimum=0)


def check_state_keys(field: str, state: Any, keys: Sequence[str]) -> None:
    """Check that ``state`` is a mapping with exactly ``keys``.

    Raises:
        ConfigError: naming ``field`` and the missing and unexpected keys.
    """
    if not isinstance(state, Mapping):
        raise ConfigError(
            f"{field} must be a dict with the keys {tuple(keys)}, got {describe(state)}"
        )
    missing = [k for k in keys if k not in state]
    unexpected = [k for k in state if k not in keys]
    if missing or unexpected:
        raise ConfigError(
            f"{field} must be a dict with the keys {tuple(keys)}: "
            f"missing {missing!r:.200}, unexpected {unexpected!r:.200}"
        )


class RewardOptions(TypedDict, total=False):
    """The keyword options every module passes on to :class:`IntrinsicReward`."""

    weight: float
    decay: float
    normalize: bool


class IntrinsicReward(abc.ABC):
    """Base class of every intrinsic-reward module.

    Lifecycle:

    1. The constructor validates and stores configuration only: no torch import,
       no networks, no random draw.
    2. :meth:`reset` (``seed``) builds and initialises everything (networks,
       random generators seeded from ``seed``, count tables, running moments).
       It must be called before use; calling it again starts afresh.
    3. :meth:`compute` (``batch``) returns the intrinsic rewards, shape
       ``(n_steps, n_envs)``: ``current_weight * raw`` (divided by the running
       std of the raw rewards when ``normalize=True``), and stores the raw
       component streams in :attr:`components` (name -> array
       ``(n_steps, n_envs)``). With ``normalize=True`` the running moments are
       updated with this batch's raw rewards *before* the division, so
       ``compute`` is then not idempotent. Apart from that, ``compute`` leaves the
       module unchanged, except for modules that evaluate a stream (SGE): see
       their docstrings.
    4. :meth:`update` (``batch``) trains the module (a no-op for modules that do
       not learn) and advances the decay counter by one.

    Using :meth:`compute` or :meth:`update` before :meth:`reset` raises
    :class:`~sgeval.errors.LifecycleError`. :meth:`state_dict` and
    :meth:`load_state_dict` round-trip the whole state exactly: a module loaded
    from a state continues identically to the one it was taken from.

    Transitions marked ``valid=False`` in the batch get reward 0 and NaN components
    and do not enter the running moments or the learning.

    Args:
        weight: multiplies the raw reward. Any finite real number.
        decay: the weight after ``u`` calls to :meth:`update` is
            ``weight * (1 - decay) ** u``. In ``[0, 1)``.
        normalize: divide the raw rewards by the running std of all raw rewards seen
            (see :mod:`sgeval.rewards.moments`).
    """

    #: Short name; the wrappers report components under ``info[name]``.
    name: ClassVar[str] = "intrinsic"
    #: Names of the component streams :meth:`compute` records.
    component_names: ClassVar[tuple[str, ...]] = ()
    #: Whether the module reads ``obs`` / ``next_obs`` (the wrappers flatten structured
    #: observations only for such modules; SGE reads sensor inputs instead).
    reads_observations: ClassVar[bool] = True

    def __init__(self, *, weight: float = 1.0, decay: float = 0.0, normalize: bool = False) -> None:
        self.weight = check_finite_scalar("weight", weight)
        self.decay = check_interval("decay", decay, 0.0, 1.0, high_open=True)
        if not isinstance(normalize, bool | np.bool_):
            raise ConfigError(f"normalize must be a bool, got {describe(normalize)}")
        self.normalize = bool(normalize)
        self.components: dict[str, NDArray[np.float64]] = {}
        self._ready = False
        self._seed: int | None = None
        self._n_envs: int | None = None
        self._n_updates = 0
        self._moments = RunningMoments.initial()

    # ------------------------------------------------------------------ public API

    @property
    def ready(self) -> bool:
        """Whether :meth:`reset` has been called."""
        return self._ready

    @property
    def seed(self) -> int | None:
        """The seed of the last :meth:`reset` (``None`` before)."""
        return self._seed

    @property
    def n_updates(self) -> int:
        """Number of :meth:`update` calls since the last :meth:`reset`."""
        return self._n_updates

    @property
    def current_weight(self) -> float:
        """``weight * (1 - decay) ** n_updates``."""
        return self.weight * (1.0 - self.decay) ** self._n_updates

    @property
    def moments(self) -> RunningMoments:
        """Running moments of the raw rewards (advanced only when ``normalize=True``)."""
        return self._moments

    def reset(self, seed: int | None = None, *, n_envs: int | None = None) -> None:
        """Build and initialise everything from ``seed``.

        Args:
            seed: non-negative int; ``None`` draws one from OS entropy (then see
                :attr:`seed` to reproduce the run).
            n_envs: number of environments the batches will have (optional; modules
                that keep per-env state, like SGE, infer it from the first batch
                otherwise).
        """
        seed_int = draw_seed(seed)
        if n_envs is not None:
            n_envs = check_int("n_envs", n_envs, minimum=1)
        self._seed = seed_int
        self._n_envs = n_envs
        self._n_updates = 0
        self._moments = RunningMoments.initial()
        self.components = {}
        self._reset(seed_int)
        self._ready = True

    def compute(self, batch: TransitionBatch) -> NDArray[np.float64]:
        """Intrinsic rewards of ``batch``, shape ``(n_steps, n_envs)``.

        Also sets :attr:`components` to the raw component streams of this batch.
        """
        self._check_ready("compute")
        self._check_batch(batch)
        raw, components = self._compute(batch)
        raw = np.asarray(raw, dtype=np.float64)
        valid = batch.valid_mask
        raw = np.where(valid, raw, 0.0)
        self.components = {
            key: np.where(valid, np.asarray(val, dtype=np.float64), np.nan)
            for key, val in components.items()
        }
        scale = self._normalizer(raw, valid) if self.normalize else 1.0
        return self.current_weight * scale * raw

    def update(self, batch: TransitionBatch) -> None:
        """Train on ``batch`` (no-op for modules that do not learn); advance the decay."""
        self._check_ready("update")
        self._check_batch(batch)
        if batch.valid_mask.any():
            self._update(batch)
        self._n_updates += 1

    def state_dict(self) -> dict[str, Any]:
        """The whole state (configuration excluded), as plain data / arrays / torch states."""
        self._check_ready("state_dict")
        return {
            "name": self.name,
            "seed": self._seed,
            "n_envs": self._n_envs,
            "n_updates": self._n_updates,
            "moments": self._moments.to_dict(),
            "module": self._state_dict(),
        }

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore a :meth:`state_dict` (resets first with the stored seed, so a fresh
        instance with the same configuration can load it).

        All or nothing: the state is loaded into a copy of this module, which replaces
        it only when the whole dict loaded.

        Raises:
            ConfigError: naming the invalid key; the module is unchanged.
        """
        check_state_keys(
            "state", state, ("name", "seed", "n_envs", "n_updates", "moments", "module")
        )
        if not isinstance(state["name"], str) or state["name"] != self.name:
            raise ConfigError(
                f"state['name'] must be {self.name!r} for {type(self).__name__}, "
                f"got {describe(state['name'])}"
            )
        if not isinstance(state["module"], Mapping):
            raise ConfigError(f"state['module'] must be a dict, got {describe(state['module'])}")
        try:
            seed = check_int("state['seed']", state["seed"], minimum=0)
            n_envs = state["n_envs"]
            if n_envs is not None:
                n_envs = check_int("state['n_envs']", n_envs, minimum=1, maximum=65_536)
            n_updates = check_int(
                "state['n_updates']", state["n_updates"], minimum=0, maximum=2**53
            )
            moments = RunningMoments.from_dict(state["moments"])
        except SGEvalError as exc:
            raise ConfigError(str(exc)) from exc
        # _reset rebuilds every attribute it touches, so a shallow copy is an independent
        # candidate; the subclass loader runs on it, then it replaces this module.
        candidate = copy.copy(self)
        try:
            candidate.reset(seed, n_envs=n_envs)
            candidate._n_updates = n_updates
            candidate._moments = moments
            candidate._load_state_dict(state["module"])
        except SGEvalError as exc:
            raise ConfigError(f"state['module'] is invalid: {exc}") from exc
        except (
            KeyError,
            TypeError,
            ValueError,
            IndexError,
            AttributeError,
            RuntimeError,
            OverflowError,
        ) as exc:
            raise ConfigError(f"state['module'] is invalid: {type(exc).__name__}: {exc}") from exc
        self.__dict__.update(candidate.__dict__)

    # ------------------------------------------------------------ for subclasses

    @abc.abstractmethod
    def _reset(self, seed: int) -> None:
        """Build and initialise the module's state from ``seed``."""

    @abc.abstractmethod
    def _compute(
        self, batch: TransitionBatch
    ) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]]]:
        """Raw (unweighted) rewards ``(n_steps, n_envs)`` and the component streams.

        Entries of invalid transitions may hold anything; the base class masks them.
        """

    def _normalizer(self, raw: NDArray[np.float64], valid: NDArray[np.bool_]) -> float:
        """The factor ``normalize=True`` applies to ``raw`` (``(n_steps, n_envs)``): by
        default, advance :attr:`moments` with the valid raw rewards and return
        ``1 / sqrt(var + 1e-8)``. RND overrides it to use the std of returns."""
        self._moments = update_moments(self._moments, raw[valid])
        return 1.0 / moments_std(self._moments)

    def _update(self, batch: TransitionBatch) -> None:  # noqa: B027 (optional hook)
        """Train on ``batch`` (called only when it holds a valid transition)."""

    @abc.abstractmethod
    def _state_dict(self) -> dict[str, Any]:
        """The module-specific state."""

    @abc.abstractmethod
    def _load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`_state_dict` (called right after :meth:`reset`)."""

    def _check_ready(self, what: str) -> None:
        if not self._ready:
            raise LifecycleError(
                f"{type(self).__name__}.{what}() called before reset(); call reset(seed) first"
            )

    def _check_batch(self, batch: Any) -> None:
        if not isinstance(batch, TransitionBatch):
            raise InputError(f"batch must be a TransitionBatch, got {describe(batch)}")

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(weight={self.weight!r}, decay={self.decay!r}, "
            f"normalize={self.normalize!r})"
        )
