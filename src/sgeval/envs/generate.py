"""A seeded family of dynamic grid pairs (layout a, then layout b), and its statistics.

:func:`generate_dynamic_pair` draws a start room and a goal room (each 1 to 3 cells a
side: a 1 x 1 room is a corridor start), two corridors of medium vibration that join them
along routes of exactly ``shortest`` actions, a block on each corridor (the cells the
switch changes), a large-vibration hall with one or two doors, and sometimes a stretch of
large vibration on a corridor. Layout a walls the block of corridor B, layout b the block
of corridor A, so the switch moves the best route. Each draw is validated by
:func:`~sgeval.envs.layouts.check_dynamic_pair`, the checker of the default pair; a draw
that fails is discarded and the next one is tried, all from one
``numpy.random.Generator`` seeded with ``seed``.

:func:`dynamic_pair` resolves a pair by name (``"default"``, ``"seed-K"``, the variants);
:func:`pair_stats` and :func:`family_stats` measure the family. Run
``python -m sgeval.envs --stats 100 --seed 0`` to print the statistics table of
``docs/environments.md``.
"""

from __future__ import annotations

import argparse
import functools
import itertools
import statistics
import sys
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from sgeval.envs.layouts import (
    ACTION_DELTAS,
    GRID_LAYOUT_A,
    GRID_LAYOUT_B,
    GRID_VARIANT_CORRIDOR_START,
    GRID_VARIANT_NEVER_WALL,
    Cell,
    Layout,
    distance_map,
    dynamic_pair_problems,
    parse_layout,
    shortest_paths,
    vibration_changes,
)
from sgeval.errors import ConfigError, describe

__all__ = [
    "MAX_ATTEMPTS",
    "NAMED_PAIRS",
    "canonical_pair_name",
    "dynamic_pair",
    "family_stats",
    "generate_dynamic_pair",
    "pair_stats",
    "stats_markdown",
]

#: Draws tried per seed before giving up (the default shape needs about 6 on average).
MAX_ATTEMPTS = 500
#: Depth-first expansions allowed per corridor draw.
_CORRIDOR_BUDGET = 400

#: The hand-made pairs by name; ``"seed-K"`` names are generated.
NAMED_PAIRS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "default": (GRID_LAYOUT_A, GRID_LAYOUT_B),
    "variant-never-wall": GRID_VARIANT_NEVER_WALL,
    "variant-corridor-start": GRID_VARIANT_CORRIDOR_START,
}


@dataclass(frozen=True)
class _Room:
    top: int
    left: int
    height: int
    width: int

    def cells(self) -> list[Cell]:
        return [
            (r, c)
            for r in range(self.top, self.top + self.height)
            for c in range(self.left, self.left + self.width)
        ]


#: The 24 orders of the four moves (a depth-first search tries one per expansion).
_ORDERS: tuple[tuple[int, ...], ...] = tuple(itertools.permutations(range(4)))


def _neighbours(cell: Cell) -> tuple[Cell, Cell, Cell, Cell]:
    r, c = cell
    return ((r - 1, c), (r, c + 1), (r + 1, c), (r, c - 1))  # the order of ACTION_DELTAS


def _manhattan(a: Cell, b: Cell) -> int:
    return abs(a[0] - b[0]) + abs(a[1] - b[1])


def _check_arguments(seed: Any, shape: Any, shortest: Any) -> tuple[int, int, int, int]:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ConfigError(f"seed must be an integer >= 0, got {describe(seed)}")
    if (
        isinstance(shape, str)
        or not isinstance(shape, Sequence)
        or len(shape) != 2
        or any(isinstance(v, bool) or not isinstance(v, int | np.integer) for v in shape)
    ):
        raise ConfigError(f"shape must be a (height, width) pair of ints, got {describe(shape)}")
    height, width = int(shape[0]), int(shape[1])
    if min(height, width) < 6:
        raise ConfigError(f"shape must be at least (6, 6), got {tuple(shape)!r}")
    if isinstance(shortest, bool) or not isinstance(shortest, int | np.integer):
        raise ConfigError(f"shortest must be an int, got {describe(shortest)}")
    # Two disjoint corridors walled from each other fit in about half of the interior.
    most = (height - 2) * (width - 2) // 4
    if not 6 <= shortest <= most:
        raise ConfigError(
            f"shortest must lie in [6, {most}] for shape {(height, width)} (a quarter of the "
            f"interior: two walled routes must fit), got {shortest!r}"
        )
    return int(seed), height, width, int(shortest)


def _draw_room(rng: np.random.Generator, height: int, width: int) -> _Room:
    h, w = (int(v) for v in rng.integers(1, 4, size=2))
    top = int(rng.integers(1, height - 1 - h + 1))
    left = int(rng.integers(1, width - 1 - w + 1))
    return _Room(top, left, h, w)


def _distances_to(end: Cell, forbidden: set[Cell]) -> dict[Cell, int]:
    """BFS distances to ``end`` through cells not in ``forbidden``."""
    to_end = {end: 0}
    queue = deque([end])
    while queue:
        cell = queue.popleft()
        for nxt in _neighbours(cell):
            if nxt not in to_end and nxt not in forbidden:
                to_end[nxt] = to_end[cell] + 1
                queue.append(nxt)
    return to_end


def _corridor(
    rng: np.random.Generator,
    start: Cell,
    end: Cell,
    steps: int,
    to_end: dict[Cell, int],
) -> list[Cell] | None:
    """A random induced path of exactly ``steps`` moves from ``start`` to ``end``.

    ``to_end`` (:func:`_distances_to`) holds the cells the path may use besides
    ``start``, and bounds the moves left. Induced: no two cells of the path touch except
    consecutive ones, so the corridor offers no shortcut. Returns None when the
    depth-first budget runs out.
    """
    path = [start]
    on_path = {start}
    # Random numbers drawn up front: one move order and one coin per expansion.
    orders = rng.integers(0, len(_ORDERS), size=_CORRIDOR_BUDGET).tolist()
    coins = (rng.random(_CORRIDOR_BUDGET) < 0.7).tolist()
    used = [0]

    def extend() -> bool:
        cell = path[-1]
        left = steps - (len(path) - 1)
        if cell == end:
            return left == 0
        k = used[0]
        if k >= _CORRIDOR_BUDGET:
            return False
        used[0] = k + 1
        options = _neighbours(cell)
        order = _ORDERS[orders[k]]
        if len(path) > 1 and coins[k]:  # prefer going straight: corridor-like
            straight = ACTION_DELTAS.index((cell[0] - path[-2][0], cell[1] - path[-2][1]))
            order = (straight, *(i for i in order if i != straight))
        for i in order:
            nxt = options[i]
            if nxt in on_path or to_end.get(nxt, left) > left - 1:
                continue
            if nxt == end and left != 1:
                continue
            if any(n in on_path and n != cell for n in _neighbours(nxt)):
                continue
            path.append(nxt)
            on_path.add(nxt)
            if extend():
                return True
            path.pop()
            on_path.discard(nxt)
        return False

    return list(path) if extend() else None


def _exit_cells(room: _Room, height: int, width: int) -> list[tuple[Cell, Cell]]:
    """``(room cell, outside neighbour)`` pairs on the room's sides, inside the border."""
    inside = set(room.cells())
    out = []
    for cell in room.cells():
        for nxt in _neighbours(cell):
            if nxt not in inside and 1 <= nxt[0] <= height - 2 and 1 <= nxt[1] <= width - 2:
                out.append((cell, nxt))
    return out


def _halo(cells: Iterable[Cell]) -> set[Cell]:
    cells = set(cells)
    return cells | {n for c in cells for n in _neighbours(c)}


def _border(height: int, width: int) -> set[Cell]:
    return {(r, c) for r in range(height) for c in range(width)} - {
        (r, c) for r in range(1, height - 1) for c in range(1, width - 1)
    }


def _draw(rng: np.random.Generator, height: int, width: int, shortest: int) -> Any:
    """One draw: ``(rows_a, rows_b)`` or None when a step found nothing."""
    room_s, room_g = _draw_room(rng, height, width), _draw_room(rng, height, width)
    cells_s, cells_g = room_s.cells(), room_g.cells()
    if _halo(cells_s) & set(cells_g):
        return None
    start = cells_s[int(rng.integers(len(cells_s)))]
    goal = cells_g[int(rng.integers(len(cells_g)))]
    if _manhattan(start, goal) > shortest or (shortest - _manhattan(start, goal)) % 2:
        return None
    border = _border(height, width)
    exits_s, exits_g = _exit_cells(room_s, height, width), _exit_cells(room_g, height, width)
    halo_s, halo_g = _halo(cells_s), _halo(cells_g)
    corridors: list[list[Cell]] = []
    for _ in range(2):
        # Corridor cells may touch a room only at their two ends, and not each other.
        taken = _halo(c for cor in corridors for c in cor)
        forbidden = border | taken | halo_s | halo_g
        path = None
        for i in rng.permutation(len(exits_g))[:4].tolist():
            rg, cg = exits_g[i]
            if cg in taken or cg in halo_s:
                continue
            to_end = _distances_to(cg, forbidden - {cg})
            options = []
            for rs, cs in exits_s:
                steps = shortest - _manhattan(start, rs) - _manhattan(rg, goal) - 2
                if cs in taken or (cs in halo_g and cs != cg) or steps < 0:
                    continue
                if cs == cg:
                    if steps == 0:
                        options.append((cs, steps))
                    continue
                near = [to_end[n] for n in _neighbours(cs) if n in to_end]
                if near and 1 + min(near) <= steps:
                    options.append((cs, steps))
            for j in rng.permutation(len(options))[:2].tolist():
                cs, steps = options[j]
                path = _corridor(rng, cs, cg, steps, to_end)
                if path is not None:
                    break
            if path is not None:
                break
        if path is None:
            return None
        corridors.append(path)
    grid = np.full((height, width), "#", dtype="<U1")
    for cell in cells_s + cells_g:
        grid[cell] = "s"
    for path in corridors:
        for cell in path:
            grid[cell] = "m"
    # Zone placement: sometimes a stretch of large vibration on one corridor.
    if rng.random() < 0.4:
        path = corridors[int(rng.integers(2))]
        n = int(rng.integers(1, min(4, len(path)) + 1))
        at = int(rng.integers(len(path) - n + 1))
        for cell in path[at : at + n]:
            grid[cell] = "l"
    # The blocks: b walls part of corridor A, a walls part (or, sometimes, all) of B.
    blocks = []
    for k, path in enumerate(corridors):
        if k == 1 and rng.random() < 0.25:
            blocks.append(list(path))
            continue
        n = int(rng.integers(1, min(3, len(path)) + 1))
        at = int(rng.integers(len(path) - n + 1))
        blocks.append(path[at : at + n])
    if not _add_hall(rng, grid, set(blocks[0]) | set(blocks[1])):
        return None
    grid[start], grid[goal] = "S", "G"
    rows_a, rows_b = grid.copy(), grid.copy()
    for cell in blocks[1]:
        rows_a[cell] = "#"
    for cell in blocks[0]:
        rows_b[cell] = "#"
    return ["".join(r) for r in rows_a], ["".join(r) for r in rows_b]


def _add_hall(rng: np.random.Generator, grid: Any, blocked: set[Cell]) -> bool:
    """Carve a large-vibration hall with one or two doors into cells free in both layouts.

    The hall is a rectangle (1-4 x 2-6 cells) drawn among all that keep one wall cell
    between it and every free cell; a door is a wall next to the hall and to exactly one
    free cell outside the blocks (so the hall is the same, and reachable, in a and b).
    """
    height, width = grid.shape
    free = {(int(r), int(c)) for r, c in zip(*np.nonzero(grid != "#"), strict=True)}
    border = _border(height, width)
    bad = np.ones((height, width), dtype=np.int64)
    bad[1:-1, 1:-1] = 0
    for cell in _halo(free):
        if 0 <= cell[0] < height and 0 <= cell[1] < width:
            bad[cell] = 1
    # csum[r, c] = bad cells in rows < r and columns < c: a rectangle's count in O(1).
    csum = np.zeros((height + 1, width + 1), dtype=np.int64)
    csum[1:, 1:] = bad.cumsum(0).cumsum(1)
    candidates = []
    for h in range(1, 5):
        for w in range(2, 7):
            tops, lefts = np.meshgrid(
                np.arange(height - h + 1), np.arange(width - w + 1), indexing="ij"
            )
            count = (
                csum[tops + h, lefts + w]
                - csum[tops, lefts + w]
                - csum[tops + h, lefts]
                + csum[tops, lefts]
            )
            candidates += [
                (h, w, int(t), int(c)) for t, c in zip(*np.nonzero(count == 0), strict=True)
            ]
    if not candidates:
        return False
    # Larger halls are likelier (weight: area squared), as small ones fit in many more places.
    weights = np.array([float(h * w) ** 2 for h, w, _, _ in candidates])
    picks = rng.choice(
        len(candidates), size=min(8, len(candidates)), replace=False, p=weights / weights.sum()
    )
    for i in picks.tolist():
        h, w, top, left = candidates[i]
        hall = _Room(top, left, h, w).cells()
        doors = []
        for cell in sorted(_halo(hall) - set(hall) - border):
            touching = [n for n in _neighbours(cell) if n in free]
            if len(touching) == 1 and touching[0] not in blocked:
                doors.append(cell)
        if not doors:
            continue
        n_doors = min(len(doors), int(rng.integers(1, 3)))
        picked = [doors[int(j)] for j in rng.choice(len(doors), size=n_doors, replace=False)]
        for cell in hall + picked:
            grid[cell] = "l"
        return True
    return False


def generate_dynamic_pair(
    seed: int, *, shape: tuple[int, int] = (12, 13), shortest: int = 19
) -> tuple[Layout, Layout]:
    """A random dynamic pair (layout a, layout b) that passes the pair checker.

    Args:
        seed: integer >= 0; the same seed gives the same pair (a
            ``numpy.random.default_rng(seed)`` drives every choice).
        shape: ``(height, width)`` of the grid, border included, each >= 6.
        shortest: the shortest route's number of actions in both layouts, in
            ``[6, (height - 2) * (width - 2) // 4]``.

    Returns:
        ``(a, b)``, named ``"seed-K-a"`` and ``"seed-K-b"``. Both satisfy every
        constraint of :func:`~sgeval.envs.layouts.dynamic_pair_problems`.

    Raises:
        ConfigError: a bad argument (naming it), or no valid pair within
            :data:`MAX_ATTEMPTS` draws (possible only for cramped shapes).
    """
    seed, height, width, shortest = _check_arguments(seed, shape, shortest)
    rng = np.random.default_rng(seed)
    for _ in range(MAX_ATTEMPTS):
        rows = _draw(rng, height, width, shortest)
        if rows is None:
            continue
        a = parse_layout(rows[0], name=f"seed-{seed}-a")
        b = parse_layout(rows[1], name=f"seed-{seed}-b")
        if not dynamic_pair_problems(a, b, shortest=shortest):
            return a, b
    raise ConfigError(
        f"seed {seed}: no valid dynamic pair of shape {(height, width)} with shortest "
        f"{shortest} in {MAX_ATTEMPTS} draws; try a larger shape or a shorter route"
    )


def canonical_pair_name(name: Any) -> str:
    """The canonical name of a pair: ``"default"``, a variant name, or ``"seed-K"``.

    A bare integer (``3`` or ``"3"``) means ``"seed-3"``.

    Raises:
        ConfigError: not a known name (the message names ``layout``).
    """
    if isinstance(name, int | np.integer) and not isinstance(name, bool) and name >= 0:
        return f"seed-{int(name)}"
    if isinstance(name, str):
        text = name.strip()
        if text in NAMED_PAIRS:
            return text
        digits = text.removeprefix("seed-")
        if digits.isdigit() and digits.isascii():
            return f"seed-{int(digits)}"
    raise ConfigError(
        f"layout must be one of {tuple(NAMED_PAIRS)}, 'seed-K' or an integer K >= 0, "
        f"got {describe(name)}"
    )


def dynamic_pair(name: Any) -> tuple[Layout, Layout]:
    """The pair named ``name`` (see :func:`canonical_pair_name`), layouts named ``NAME-a/b``.

    Pairs are cached by name (layouts are immutable), so configs that name a generated
    pair do not generate it again on every copy.
    """
    return _named_pair(canonical_pair_name(name))


@functools.lru_cache(maxsize=128)
def _named_pair(canon: str) -> tuple[Layout, Layout]:
    if canon in NAMED_PAIRS:
        rows_a, rows_b = NAMED_PAIRS[canon]
        return parse_layout(rows_a, name=f"{canon}-a"), parse_layout(rows_b, name=f"{canon}-b")
    return generate_dynamic_pair(int(canon.removeprefix("seed-")))


# -- statistics ----------------------------------------------------------------------------
def _shortest_cells(layout: Layout) -> set[Cell]:
    from_start, to_goal = distance_map(layout), distance_map(layout, layout.goal)
    total = layout.shortest_path_length
    mask = (from_start >= 0) & (to_goal >= 0) & (from_start + to_goal == total)
    return {(int(r), int(c)) for r, c in zip(*np.nonzero(mask), strict=True)}


def _room_size(layout: Layout, cell: Cell) -> int:
    """Free cells of the small-vibration region around ``cell`` (1: a corridor cell)."""
    seen, todo = {cell}, [cell]
    while todo:
        for nxt in _neighbours(todo.pop()):
            if nxt not in seen and not layout.is_wall(nxt) and layout.vibration_at(nxt) == "s":
                seen.add(nxt)
                todo.append(nxt)
    return len(seen)


def _detour(a: Layout, b: Layout) -> int:
    """Extra actions in b for walking a shortest route of a up to b's wall, then the
    shortest way to G in b (the best such route of a)."""
    to_goal_b = distance_map(b, b.goal)
    best = None
    for path in shortest_paths(a, limit=100_000):
        first = next((i for i, cell in enumerate(path) if b.is_wall(cell)), None)
        if first is None:  # not a valid pair: this route of a is open in b
            continue
        extra = (first - 1) + int(to_goal_b[path[first - 1]]) - a.shortest_path_length
        best = extra if best is None else min(best, extra)
    return -1 if best is None else best


def pair_stats(a: Layout, b: Layout) -> dict[str, int]:
    """Structural statistics of one valid pair (definitions in ``docs/environments.md``).

    Returns:
        ``free_a``, ``free_b``: free cells; ``large_a``: large-vibration cells of a;
        ``start_room``, ``goal_room``: cells of the small region holding S / G (1: a
        corridor cell); ``shared``: cells on both a's and b's shortest routes (S and G
        included); ``detour``: extra actions in b for an agent that walks a's route up to
        b's wall and then takes the shortest way to G (the best route of a);
        ``changes_b``: the fewest zone changes along b's shortest routes (4 or more: the
        route crosses a third zone); ``opened``: cells on b's shortest routes that are
        walls in a; ``opened_bumpable``: those next to a cell reachable in a (a wall the
        agent could bump into); ``opened_by_route``: 1 if one of them is next to a cell of
        a's shortest routes; ``bump_distance``: actions in a from S to the nearest cell
        next to a bumpable opened cell.
    """
    route_a, route_b = _shortest_cells(a), _shortest_cells(b)
    reach_a = distance_map(a)
    opened = [c for c in route_b if a.is_wall(c)]
    touching = {
        c: [n for n in _neighbours(c) if a.in_bounds(n) and reach_a[n] >= 0] for c in opened
    }
    bumpable = [c for c in opened if touching[c]]
    near = [int(reach_a[n]) for c in bumpable for n in touching[c]]
    return {
        "free_a": int(a.free_mask().sum()),
        "free_b": int(b.free_mask().sum()),
        "large_a": len(a.cells_of("l")),
        "start_room": _room_size(a, a.start),
        "goal_room": _room_size(a, a.goal),
        "shared": len(route_a & route_b),
        "detour": _detour(a, b),
        "changes_b": min(vibration_changes(b, p) for p in shortest_paths(b, limit=100_000)),
        "opened": len(opened),
        "opened_bumpable": len(bumpable),
        "opened_by_route": int(any(n in route_a for c in bumpable for n in touching[c])),
        "bump_distance": min(near) if near else -1,
    }


def family_stats(
    n: int, *, seed: int = 0, shape: tuple[int, int] = (12, 13), shortest: int = 19
) -> dict[str, dict[str, float]]:
    """:func:`pair_stats` over the pairs of seeds ``seed, ..., seed + n - 1``.

    Returns:
        Statistic name -> ``{"min", "median", "max", "mean"}``; and under
        ``"any_bumpable"`` / ``"corridor_start"`` the fraction of pairs with an opened
        cell the agent could bump into in a / with a one-cell start region (as ``mean``).
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ConfigError(f"n must be an integer >= 1, got {describe(n)}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"seed must be an integer >= 0, got {describe(seed)}")
    rows = [
        pair_stats(*generate_dynamic_pair(k, shape=shape, shortest=shortest))
        for k in range(seed, seed + n)
    ]
    out: dict[str, dict[str, float]] = {}
    for key in rows[0]:
        values = [r[key] for r in rows]
        out[key] = {
            "min": min(values),
            "median": float(statistics.median(values)),
            "max": max(values),
            "mean": float(np.mean(values)),
        }
    for key, test in (
        ("any_bumpable", lambda r: r["opened_bumpable"] > 0),
        ("corridor_start", lambda r: r["start_room"] == 1),
    ):
        frac = float(np.mean([test(r) for r in rows]))
        out[key] = {"min": frac, "median": frac, "max": frac, "mean": frac}
    return out


def stats_markdown(stats: dict[str, dict[str, float]]) -> str:
    """:func:`family_stats` as a Markdown table (statistic, min, median, max, mean)."""
    lines = ["| statistic | min | median | max | mean |", "|---|--:|--:|--:|--:|"]
    for key, s in stats.items():
        cells = [f"{s[k]:g}" if k != "mean" else f"{s[k]:.3g}" for k in ("min", "median", "max")]
        lines.append(f"| {key} | " + " | ".join(cells) + f" | {s['mean']:.3g} |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m sgeval.envs``: print family statistics or draw one pair."""
    from sgeval.envs.layouts import render, shortest_path

    parser = argparse.ArgumentParser(prog="python -m sgeval.envs")
    parser.add_argument("--stats", type=int, metavar="N", help="statistics over N seeds")
    parser.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    parser.add_argument("--show", metavar="NAME", help="draw the pair NAME (e.g. seed-3)")
    args = parser.parse_args(argv)
    try:
        if args.show is not None:
            for lay in dynamic_pair(args.show):
                print(f"{lay.name}:")
                print(render(lay, path=shortest_path(lay)))
                print()
        if args.stats is not None:
            print(stats_markdown(family_stats(args.stats, seed=args.seed)))
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0
