"""The paper's published numbers (Okada & Kurashige 2025, Tables 5 and 9).

:data:`PAPER_RESULTS` has exactly the form of a run's ``summary.json`` (without the
per-seed list, which the paper does not give), so a run and the paper can be read side
by side with the same keys. Source: the paper's Tables 5 and 9, as ``docs/reproduction.md``
sets them beside the runs.
"""

from __future__ import annotations

from typing import Any

__all__ = ["PAPER_RESULTS", "TABLE9_BOUNDS", "VIBRATIONS"]

#: Vibration zone letter of the environments -> the name used in summaries and tables.
VIBRATIONS: dict[str, str] = {"s": "small", "m": "medium", "l": "large"}


def _ms(mean: float, std: float) -> dict[str, float]:
    return {"mean": mean, "std": std}


PAPER_RESULTS: dict[str, Any] = {
    # Table 5: mean and standard deviation of the evaluation value per vibration type
    # (one run, one-dimensional corridor).
    "table5": {
        method: dict(zip(VIBRATIONS.values(), cells, strict=True))
        for method, cells in {
            "previous": (_ms(0.9717, 0.0732), _ms(0.9448, 0.0620), _ms(0.5797, 0.3483)),
            "prototype": (_ms(0.8219, 0.0890), _ms(0.8911, 0.0836), _ms(0.5028, 0.3506)),
            "proposed": (_ms(0.8330, 0.0881), _ms(0.8836, 0.0809), _ms(0.4630, 0.2974)),
        }.items()
    },
    # Table 9: total number of actions over 800 trials, mean and standard deviation over
    # 5 repetitions (two-dimensional grid, layout a then b from trial 401).
    "table9": {
        "previous": {"total_actions_mean": 79794.8, "total_actions_std": 93.7},
        "prototype": {"total_actions_mean": 20205.6, "total_actions_std": 884.8},
        "proposed": {"total_actions_mean": 20069.6, "total_actions_std": 462.5},
    },
}

#: Table 9's floor (800 trials x 19 actions) and ceiling (800 x 100).
TABLE9_BOUNDS: dict[str, int] = {"floor": 800 * 19, "ceiling": 800 * 100}
