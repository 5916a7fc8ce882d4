"""NoisyTVGrid: a grid with calm, learnable and noisy-TV zones.

The benchmark in which SGE is compared with prediction-error curiosity (ICM, RND) and
count-based exploration. A noisy TV is a source of unpredictable input that
prediction-error curiosity never stops finding interesting; the design rationale is in
``docs/environments.md``.
"""

from __future__ import annotations

from typing import Any, ClassVar, Unpack

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from sgeval._validation import check_choice, check_int, check_positive
from sgeval.envs._base import GridOptions, GridSensorEnv, check_reset_options, check_reset_seed
from sgeval.envs.layouts import NOISY_TV_CHARS, NOISY_TV_DEFAULT, Cell, as_layout
from sgeval.envs.sensors import periodic_signal

__all__ = ["NoisyTVGrid"]

OBS_MODES = ("dict", "cell")
LEARNABLE_PHASES = ("cell", "clock")


class NoisyTVGrid(GridSensorEnv[Any]):
    """A walled grid with calm, learnable and noisy-TV cells (layout chars ``#SGsmlpT``).

    Sensor inputs of the cell where an action ends (``info["sensor"]``, float64
    ``(n_inputs,)``):

    * ``s``/``m``/``l`` (and ``S``/``G``): Eq. 19 vibration, ``A * U`` (``signal`` as in
      :class:`~sgeval.envs.grid.VibrationGrid`).
    * ``p`` (learnable): ``A_p * sin(2 pi (t0 + n) / learnable_period)``, ``n = 1..n_inputs``;
      ``learnable_phase="cell"`` sets ``t0`` to the cell's flat index (each cell has its
      own fixed waveform), ``"clock"`` to the number of inputs emitted since reset (one
      continuous signal across actions). Deterministic, so an autoregressive predictor
      learns it.
    * ``T`` (noisy TV): ``A_T * U``, a new ``U ~ Uniform(-1, 1)`` per input (always i.i.d.).

    Observation features (``obs_mode="dict"``): ``[row / height, col / width, tv_1..tv_k]``,
    float32, where the ``k = n_tv_features`` TV channels are ``tv_feature_scale * N(0, 1)``
    draws on TV cells and 0 elsewhere: unpredictable observations on the TV, so a forward
    model (ICM) or a random-network predictor (RND) keeps a high error there.

    Args:
        layout: the layout (default :data:`~sgeval.envs.layouts.NOISY_TV_DEFAULT`).
        goal_reward, step_reward, wall_reward, reward_mode, max_steps: as in
            :class:`~sgeval.envs.grid.VibrationGrid` (defaults 2.0, -1.0, -10.0,
            ``"replace"``, 100).
        n_inputs: sensor inputs per action (default 100).
        amplitudes: overrides of ``{"s": 0.5, "m": 2.5, "l": 9.5, "p": 2.5, "T": 9.5}``.
        signal: ``"iid"`` or ``"per_action"`` for the ``s``/``m``/``l`` zones.
        period: waveform period for ``signal="per_action"`` (default 25).
        learnable_period: period ``T`` of the learnable signal in inputs (default 40).
        learnable_phase: ``"cell"`` (default) or ``"clock"``.
        n_tv_features: number of TV channels ``k`` in the features (default 8, may be 0).
        tv_feature_scale: standard deviation of the TV channels (default 1.0).
        obs_mode: ``"dict"`` (default) ``{"cell": Discrete(h*w), "features": Box}`` or
            ``"cell"`` (plain ``Discrete(h*w)``, for tabular agents).
        render_mode: None, ``"ansi"`` (text) or ``"rgb_array"`` (a uint8 image).

    Info (reset and step): ``sensor``, ``cell``, ``zone`` (and the same letter under
    ``vibration``), ``at_tv``, ``steps``, ``wall_hit``.
    """

    zones: ClassVar[str] = "smlpT"

    def __init__(
        self,
        layout: Any = None,
        *,
        learnable_period: float = 40.0,
        learnable_phase: str = "cell",
        n_tv_features: int = 8,
        tv_feature_scale: float = 1.0,
        obs_mode: str = "dict",
        **options: Unpack[GridOptions],
    ) -> None:
        raw = NOISY_TV_DEFAULT if layout is None else layout
        self._layout = as_layout(raw, name="noisy_tv", allowed=NOISY_TV_CHARS)
        super().__init__(**options)
        self.learnable_period = check_positive("learnable_period", learnable_period)
        self.learnable_phase = check_choice("learnable_phase", learnable_phase, LEARNABLE_PHASES)
        self.n_tv_features = check_int("n_tv_features", n_tv_features, minimum=0)
        self.tv_feature_scale = check_positive(
            "tv_feature_scale", tv_feature_scale, allow_zero=True
        )
        self.obs_mode = check_choice("obs_mode", obs_mode, OBS_MODES)
        n_cells = self._layout.n_cells
        self.observation_space: spaces.Space[Any]
        if self.obs_mode == "dict":
            self.observation_space = spaces.Dict(
                {
                    "cell": spaces.Discrete(n_cells),
                    "features": spaces.Box(
                        -np.inf, np.inf, shape=(2 + self.n_tv_features,), dtype=np.float32
                    ),
                }
            )
        else:
            self.observation_space = spaces.Discrete(n_cells)
        self._clock = 0

    @property
    def n_features(self) -> int:
        """Length of the feature vector: 2 + ``n_tv_features``."""
        return 2 + self.n_tv_features

    def _sensor(self, cell: Cell) -> NDArray[np.float64]:
        zone = self._layout.vibration_at(cell)
        amp = self.amplitudes[zone]
        if zone == "p":
            t0 = self._layout.index(cell) if self.learnable_phase == "cell" else self._clock
            out = periodic_signal(amp, self.n_inputs, period=self.learnable_period, t0=t0)
        elif zone == "T":
            out = amp * self.np_random.uniform(-1.0, 1.0, size=self.n_inputs)
        else:
            out = self._vibration(zone)
        self._clock += self.n_inputs
        return out

    def _observe(self, wall_hit: bool) -> tuple[Any, dict[str, Any]]:
        cell = self._current_cell()
        zone = self._layout.vibration_at(cell)
        at_tv = zone == "T"
        sensor = self._sensor(cell)
        features = np.zeros(self.n_features, dtype=np.float32)
        features[0] = cell[0] / self._layout.height
        features[1] = cell[1] / self._layout.width
        if at_tv:
            # Drawn in both obs modes so a seed gives the same sensors whatever the mode.
            noise = self.np_random.standard_normal(self.n_tv_features)
            features[2:] = self.tv_feature_scale * noise
        index = np.int64(self._layout.index(cell))
        obs: Any = {"cell": index, "features": features} if self.obs_mode == "dict" else index
        info = {
            "sensor": sensor,
            "cell": cell,
            "zone": zone,
            "vibration": zone,
            "at_tv": at_tv,
            "steps": self.steps,
            "wall_hit": wall_hit,
        }
        return obs, info

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Start an episode at ``S``; ``options`` must be empty or None."""
        check_reset_options(options, ())  # validated before reseeding: a rejection changes nothing
        super().reset(seed=check_reset_seed(seed))
        self.cell = self._layout.start
        self.steps = 0
        self._clock = 0
        self._done = False
        return self._observe(False)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """One move; returns ``(obs, reward, terminated, truncated, info)``."""
        _, wall_hit, reward, terminated, truncated = self._grid_move(action)
        obs, info = self._observe(wall_hit)
        return obs, reward, terminated, truncated, info
