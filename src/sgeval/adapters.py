"""Sensor adapters: SGE's sensor inputs for environments that have no sensor.

SGE evaluates the stream of sensor inputs that arrive *during* each action (the
paper's vibration sensor gives 100 per action). An environment such as CartPole,
FrozenLake or MiniGrid gives one observation per step and no sensor; these adapters
make one (see ``docs/sensors.md``):

* :class:`ObservationSensor`: chosen observation dimensions, each a sensor
  (a ``sensor_fn`` for :class:`~sgeval.rewards.SGEReward`, or the ``read`` of a
  :class:`FrameSkipSensor`);
* :class:`MotionSensor`: a simulated accelerometer from the agent's change of
  position per step, ``n_inputs`` noisy readings per action (a Gymnasium wrapper);
* :class:`FrameSkipSensor`: the sub-steps of a frame-skip as one action's inputs
  (a Gymnasium wrapper).

Not to be confused with :mod:`sgeval.envs.sensors`, the paper's Eq. 19 signal.

The SVR predictor restarts at every action and needs a few inputs before it
forecasts from a fit (:func:`min_inputs`); an adapter that gives an action fewer
inputs warns once, naming the fix.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from sgeval._validation import check_int, check_positive
from sgeval.errors import ConfigError, InputError, LifecycleError, describe

__all__ = ["FrameSkipSensor", "MotionSensor", "ObservationSensor", "min_inputs"]


def min_inputs(predictor: Any = "svr") -> int:
    """Fewest inputs per action for which ``predictor`` forecasts from a fit at least once.

    The predictor restarts at every action: the first input has no history, and an
    autoregressive window ``k`` needs ``k`` inputs to build a feature and
    ``min_samples`` pairs to fit, so ``k + min_samples + 1`` (3 for the paper's
    AR(1) SVR). Names other than ``"svr"`` and objects without ``window`` count as
    window 1, ``min_samples`` 1.
    """
    window = int(getattr(predictor, "window", 1))
    samples = int(getattr(predictor, "min_samples", 1))
    return window + samples + 1


def _warn_few_inputs(who: str, n: int, fix: str) -> None:
    need = min_inputs()
    if n < need:
        warnings.warn(
            f"{who} gives {n} input(s) per action, fewer than the {need} SGE's SVR "
            f"predictor needs to fit (it restarts at every action); {fix}",
            UserWarning,
            stacklevel=3,
        )


def _check_wrapper_args(sensor_key: Any, name: str, fn: Any) -> None:
    """Validate a wrapper's ``sensor_key`` (a str) and its optional callable ``name``."""
    if fn is not None and not callable(fn):
        raise ConfigError(f"{name} must be callable or None, got {describe(fn)}")
    if not isinstance(sensor_key, str):
        raise ConfigError(f"sensor_key must be a str, got {describe(sensor_key)}")


class ObservationSensor:
    """Chosen observation dimensions, each one a sensor with one input per step.

    Call it as ``sensor(obs, info)``: returns float64 ``(n_sensors, 1)``, one row per
    chosen dimension. Give :class:`~sgeval.rewards.SGEReward` ``n_sensors`` to match:
    each row then has its own evaluator and the action's reward is the mean of theirs
    (:class:`~sgeval.evaluators.MultiSensorEvaluator`, ambiguity A11).
    :meth:`values` gives the flat ``(n_sensors,)`` vector, which is what
    :class:`FrameSkipSensor` collects at each sub-step, giving an action ``skip``
    inputs per sensor. One input per action is too few for the predictor, so the
    first call warns once and names that fix.

    Args:
        keys: keys of a Dict observation whose values are used (each flattened, in
            this order); ``None`` uses the whole observation.
        indices: indices into the (selected, flattened) observation; ``None`` keeps
            all of it.
    """

    def __init__(
        self, keys: Sequence[str] | None = None, indices: Sequence[int] | None = None
    ) -> None:
        if keys is not None and (
            isinstance(keys, str)
            or not isinstance(keys, Sequence)
            or not keys
            or not all(isinstance(k, str) for k in keys)
        ):
            raise ConfigError(f"keys must be a non-empty list of str or None, got {describe(keys)}")
        if indices is not None:
            if isinstance(indices, str) or not isinstance(indices, Sequence) or not indices:
                raise ConfigError(
                    f"indices must be a non-empty list of int or None, got {describe(indices)}"
                )
            indices = [check_int(f"indices[{i}]", v, minimum=0) for i, v in enumerate(indices)]
        self.keys = None if keys is None else tuple(keys)
        self.indices = None if indices is None else tuple(indices)
        self._warned = False

    def values(self, obs: Any) -> NDArray[np.float64]:
        """The chosen dimensions of one observation, float64 ``(n_sensors,)``."""
        if self.keys is not None:
            if not isinstance(obs, Mapping):
                raise InputError(
                    f"ObservationSensor(keys={list(self.keys)}) needs a dict observation, "
                    f"got {describe(obs)}"
                )
            missing = [k for k in self.keys if k not in obs]
            if missing:
                raise InputError(f"observation has no key(s) {missing}; it has {sorted(obs)}")
            flat = np.concatenate([np.asarray(obs[k], dtype=np.float64).ravel() for k in self.keys])
        else:
            flat = np.asarray(obs, dtype=np.float64).ravel()
        if self.indices is None:
            return flat
        if max(self.indices) >= flat.size:
            raise InputError(
                f"indices {list(self.indices)} out of range for an observation of "
                f"{flat.size} values"
            )
        return flat[list(self.indices)]

    def __call__(self, obs: Any, info: Mapping[str, Any]) -> NDArray[np.float64]:
        """``(n_sensors, 1)``: one input per sensor for this action."""
        out = self.values(obs)[:, None]
        if not self._warned:
            self._warned = True
            _warn_few_inputs(
                "ObservationSensor",
                1,
                "wrap the env in sgeval.adapters.FrameSkipSensor(env, skip=8, read=sensor) so "
                "that each action's sub-steps become its inputs",
            )
        return out


def _default_position(env: gym.Env[Any, Any], obs: Any, info: Mapping[str, Any]) -> Any:
    if "cell" in info:  # the sgeval envs
        return info["cell"]
    pos = getattr(env.unwrapped, "agent_pos", None)  # MiniGrid
    if pos is not None:
        return pos
    raise ConfigError(
        "MotionSensor found no position (no info['cell'], no env.unwrapped.agent_pos); "
        "pass position_fn=lambda env, obs, info: ... returning the agent's position"
    )


class MotionSensor(gym.Wrapper[Any, Any, Any, Any]):
    """A simulated accelerometer: ``n_inputs`` noisy readings per action in ``info``.

    Each step, the agent's velocity is its change of position ``v_t = p_t - p_{t-1}``
    and the step's acceleration ``a_t = v_t - v_{t-1}`` (both zero at reset). The
    readings of the action are a half-sine pulse of that magnitude plus Gaussian noise:

    ``psi_k = |a_t| * (pi / 2) * sin(pi (k + 1/2) / n_inputs) + noise * N(0, 1)``,
    ``k = 0..n_inputs-1`` (the ``pi / 2`` makes the pulse's mean ``|a_t|``).

    A move at constant speed reads as noise only; a start, a stop (a wall) or a turn
    as a pulse. The readings go to ``info[sensor_key]`` (float64 ``(n_inputs,)``),
    where :class:`~sgeval.rewards.SGEReward` reads them.

    Seeding: the noise comes from a generator seeded with ``seed`` at construction
    and reseeded from ``reset(seed=s)`` (so a seeded reset reproduces the readings).

    Args:
        env: the environment.
        n_inputs: readings per action (>= 1; fewer than :func:`min_inputs` warns once).
        noise: standard deviation of the sensor noise (>= 0).
        position_fn: ``(env, obs, info) -> position`` (any shape); default
            ``info["cell"]`` (the sgeval envs) or ``env.unwrapped.agent_pos`` (MiniGrid).
        sensor_key: info key of the readings.
        seed: seed of the noise before the first seeded reset (None: OS entropy).
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        n_inputs: int = 20,
        noise: float = 0.05,
        *,
        position_fn: Callable[[gym.Env[Any, Any], Any, Mapping[str, Any]], Any] | None = None,
        sensor_key: str = "sensor",
        seed: int | None = None,
    ) -> None:
        n_inputs = check_int("n_inputs", n_inputs, minimum=1)
        noise = check_positive("noise", noise, allow_zero=True)
        _check_wrapper_args(sensor_key, "position_fn", position_fn)
        seed = seed if seed is None else check_int("seed", seed, minimum=0)
        super().__init__(env)
        self.n_inputs, self.noise = n_inputs, noise
        self.position_fn = position_fn
        self.sensor_key = sensor_key
        self._rng = np.random.default_rng(seed)
        self._pos: NDArray[np.float64] | None = None
        self._vel: NDArray[np.float64] | None = None
        self._pulse = (np.pi / 2) * np.sin(np.pi * (np.arange(self.n_inputs) + 0.5) / self.n_inputs)
        _warn_few_inputs(
            "MotionSensor", self.n_inputs, f"pass n_inputs >= {min_inputs()} (e.g. 20)"
        )

    def _position(self, obs: Any, info: Mapping[str, Any]) -> NDArray[np.float64]:
        fn = self.position_fn or _default_position
        return np.asarray(fn(self.env, obs, info), dtype=np.float64).ravel()

    def readings(self, acceleration: float) -> NDArray[np.float64]:
        """The ``n_inputs`` readings of one action of acceleration magnitude ``acceleration``
        (advances the noise generator)."""
        return acceleration * self._pulse + self.noise * self._rng.standard_normal(self.n_inputs)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset the env and the motion state (a seed also reseeds the noise)."""
        obs, info = self.env.reset(seed=seed, options=options)
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self._pos = self._position(obs, info)
        self._vel = np.zeros_like(self._pos)
        info = dict(info)
        info[self.sensor_key] = self.readings(0.0)
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step the env and put the action's readings in ``info[sensor_key]``."""
        if self._pos is None or self._vel is None:
            raise LifecycleError("MotionSensor.step() called before reset(); call reset() first")
        obs, reward, terminated, truncated, info = self.env.step(action)
        pos = self._position(obs, info)
        vel = pos - self._pos
        accel = float(np.linalg.norm(vel - self._vel))
        self._pos, self._vel = pos, vel
        info = dict(info)
        info[self.sensor_key] = self.readings(accel)
        return obs, reward, terminated, truncated, info


class FrameSkipSensor(gym.Wrapper[Any, Any, Any, Any]):
    """Frame-skip: one action repeated ``skip`` times; the sub-steps are its inputs.

    The agent's action is applied ``skip`` times (fewer if the episode ends), the
    rewards are summed, and the last sub-step's observation, flags and info are
    returned. ``info[sensor_key]`` holds the sub-steps' readings as one action's
    inputs, in order:

    * ``read`` an :class:`ObservationSensor`: its :meth:`~ObservationSensor.values` at
      each sub-step, float64 ``(n_sensors, n_substeps)``;
    * ``read`` another callable ``(obs, info) -> values``: its values at each sub-step
      (a scalar or ``(m,)`` each), ``(n_substeps * m,)`` joined in order;
    * ``read=None``: each sub-step's own ``info[sensor_key]`` joined in order.

    Args:
        env: the environment.
        skip: sub-steps per action (>= 1; a ``skip`` giving fewer inputs than
            :func:`min_inputs` warns once).
        read: what to read at each sub-step (see above).
        sensor_key: info key of the inputs (read from the sub-steps with ``read=None``).
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        skip: int = 8,
        read: Callable[[Any, Mapping[str, Any]], Any] | None = None,
        *,
        sensor_key: str = "sensor",
    ) -> None:
        skip = check_int("skip", skip, minimum=1)
        _check_wrapper_args(sensor_key, "read", read)
        super().__init__(env)
        self.skip = skip
        self.read = read
        self.sensor_key = sensor_key
        if read is not None:
            _warn_few_inputs("FrameSkipSensor", self.skip, f"pass skip >= {min_inputs()}")

    def _read(self, obs: Any, info: Mapping[str, Any]) -> NDArray[np.float64]:
        if isinstance(self.read, ObservationSensor):
            return self.read.values(obs)
        if self.read is not None:
            return np.asarray(self.read(obs, info), dtype=np.float64).ravel()
        if self.sensor_key not in info:
            raise InputError(
                f"FrameSkipSensor(read=None) needs info[{self.sensor_key!r}] at each "
                f"sub-step, got keys {sorted(info)}; pass read="
            )
        return np.asarray(info[self.sensor_key], dtype=np.float64).ravel()

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Apply ``action`` up to ``skip`` times; the sub-steps' readings are its inputs."""
        total = 0.0
        rows: list[NDArray[np.float64]] = []
        for _ in range(self.skip):
            obs, reward, terminated, truncated, info = self.env.step(action)
            total += float(reward)
            rows.append(self._read(obs, info))
            if terminated or truncated:
                break
        info = dict(info)
        stacked = np.stack(rows, axis=1) if isinstance(self.read, ObservationSensor) else None
        info[self.sensor_key] = stacked if stacked is not None else np.concatenate(rows)
        return obs, total, terminated, truncated, info
