"""Gymnasium environments of the SGE experiments.

Importing this package registers (once):

* ``sgeval/VibrationCorridor-v0``: :class:`VibrationCorridor` (paper Section 4.1).
* ``sgeval/VibrationGrid-v0``: :class:`VibrationGrid` (paper Section 4.2).
* ``sgeval/NoisyTVGrid-v0``: :class:`NoisyTVGrid` (noisy-TV benchmark).

Layouts are data (:mod:`sgeval.envs.layouts`); a seeded family of dynamic grid pairs is
:func:`generate_dynamic_pair` (:mod:`sgeval.envs.generate`); see ``docs/environments.md``.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from sgeval.envs.corridor import VibrationCorridor
from sgeval.envs.generate import dynamic_pair, generate_dynamic_pair
from sgeval.envs.grid import VibrationGrid
from sgeval.envs.layouts import (
    CORRIDOR_DEFAULT,
    GRID_LAYOUT_A,
    GRID_LAYOUT_B,
    GRID_VARIANT_CORRIDOR_START,
    GRID_VARIANT_NEVER_WALL,
    NOISY_TV_DEFAULT,
    Layout,
    LayoutError,
    check_dynamic_pair,
    parse_layout,
    render,
    shortest_path,
)
from sgeval.envs.noisy_tv import NoisyTVGrid
from sgeval.envs.sensors import DEFAULT_AMPLITUDES

__all__ = [
    "CORRIDOR_DEFAULT",
    "DEFAULT_AMPLITUDES",
    "ENV_IDS",
    "GRID_LAYOUT_A",
    "GRID_LAYOUT_B",
    "GRID_VARIANT_CORRIDOR_START",
    "GRID_VARIANT_NEVER_WALL",
    "NOISY_TV_DEFAULT",
    "Layout",
    "LayoutError",
    "NoisyTVGrid",
    "VibrationCorridor",
    "VibrationGrid",
    "check_dynamic_pair",
    "dynamic_pair",
    "generate_dynamic_pair",
    "parse_layout",
    "register_envs",
    "render",
    "shortest_path",
]

#: Gymnasium id -> entry point of each environment.
ENV_IDS: dict[str, str] = {
    "sgeval/VibrationCorridor-v0": "sgeval.envs.corridor:VibrationCorridor",
    "sgeval/VibrationGrid-v0": "sgeval.envs.grid:VibrationGrid",
    "sgeval/NoisyTVGrid-v0": "sgeval.envs.noisy_tv:NoisyTVGrid",
}


def register_envs() -> None:
    """Register the environments with Gymnasium; ids already registered are left alone.

    The environments truncate by themselves (``max_steps``), so no TimeLimit wrapper is
    added.
    """
    for env_id, entry_point in ENV_IDS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point)


register_envs()
