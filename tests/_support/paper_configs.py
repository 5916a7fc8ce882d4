"""Tiny configurations shared by the experiment and CLI tests (fast predictor, few trials)."""

from __future__ import annotations

from sgeval.paper import Table5Config, Table9Config

#: A 5 x 7 grid: S, a medium corridor, G; the bottom corridor is large vibration.
TINY_A = ("#######", "#SmmmG#", "#s###s#", "#lllll#", "#######")
#: Layout b closes the top corridor: the route goes round the bottom.
TINY_B = ("#######", "#Sm#mG#", "#s###s#", "#lllll#", "#######")


def tiny9(**changes: object) -> Table9Config:
    base: dict[str, object] = {
        "predictor": "last",
        "seeds": 2,
        "trials": 8,
        "switch_after": 4,
        "max_steps": 30,
        "layouts": (TINY_A, TINY_B),
        "epsilon": 0.1,
    }
    base.update(changes)
    return Table9Config(**base)  # type: ignore[arg-type]


def tiny5(**changes: object) -> Table5Config:
    base: dict[str, object] = {"predictor": "last", "layout": "SsssmmmlllG"}
    base.update(changes)
    return Table5Config(**base)  # type: ignore[arg-type]
