"""Grid layouts as data: parsing, validation, shortest paths and rendering.

A layout is a list of equal-length strings, one character per cell:

====  ==========================================================
char  cell
====  ==========================================================
``#`` wall
``S`` start (small vibration)
``G`` goal (small vibration)
``s`` free cell, small vibration
``m`` free cell, medium vibration
``l`` free cell, large vibration
``p`` free cell, learnable periodic signal (NoisyTVGrid only)
``T`` free cell, noisy TV (NoisyTVGrid only)
====  ==========================================================

:func:`parse_layout` turns the strings into a validated, immutable :class:`Layout`.
Cells are ``(row, col)`` pairs, row 0 at the top; the flat index of a cell is
``row * width + col``. Moves are 4-neighbour in the action order of the grid
environments: 0 up, 1 right, 2 down, 3 left.

The default layouts of the three environments are defined at the bottom of this
module (see ``docs/environments.md`` for their design and the paper constraints
each satisfies).
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sgeval.errors import ConfigError, describe

__all__ = [
    "ACTION_DELTAS",
    "ACTION_NAMES",
    "CORRIDOR_DEFAULT",
    "GRID_CHARS",
    "GRID_LAYOUT_A",
    "GRID_LAYOUT_B",
    "GRID_VARIANT_CORRIDOR_START",
    "GRID_VARIANT_NEVER_WALL",
    "KNOWN_CHARS",
    "NOISY_TV_CHARS",
    "NOISY_TV_DEFAULT",
    "Cell",
    "Layout",
    "LayoutError",
    "as_layout",
    "check_dynamic_pair",
    "distance_map",
    "dynamic_pair_problems",
    "generate_dynamic_pair",
    "is_path",
    "parse_layout",
    "path_actions",
    "render",
    "shortest_path",
    "shortest_paths",
    "vibration_changes",
    "vibration_runs",
]

Cell = tuple[int, int]

#: Row and column change of each action: 0 up, 1 right, 2 down, 3 left.
ACTION_DELTAS: tuple[Cell, ...] = ((-1, 0), (0, 1), (1, 0), (0, -1))
ACTION_NAMES: tuple[str, ...] = ("up", "right", "down", "left")

#: Characters of a VibrationGrid / VibrationCorridor layout.
GRID_CHARS = "#SGsml"
#: Characters of a NoisyTVGrid layout (the grid characters plus TV and periodic cells).
NOISY_TV_CHARS = GRID_CHARS + "pT"
KNOWN_CHARS = NOISY_TV_CHARS

_CHAR_MEANING = {
    "#": "wall",
    "S": "start (small vibration)",
    "G": "goal (small vibration)",
    "s": "small vibration",
    "m": "medium vibration",
    "l": "large vibration",
    "p": "learnable periodic signal",
    "T": "noisy TV",
}


class LayoutError(ConfigError):
    """A layout is malformed; the message names the layout, row and column."""


def _where(cell: Cell) -> str:
    return f"row {cell[0]}, column {cell[1]}"


@dataclass(frozen=True, eq=False, repr=False)
class Layout:
    """A validated grid layout. Build one with :func:`parse_layout`.

    Attributes:
        name: the name used in error messages and renders.
        rows: the layout strings, shape ``(height,)`` of strings of length ``width``.
        chars: shape ``(height, width)``, dtype ``<U1``: the characters.
        vibration: shape ``(height, width)``, dtype ``<U1``: the zone of each cell,
            ``"s"``, ``"m"``, ``"l"``, ``"p"`` or ``"T"`` for free cells (``S`` and
            ``G`` are ``"s"``) and ``"#"`` for walls.
        start: ``(row, col)`` of ``S``.
        goal: ``(row, col)`` of ``G``.
        shortest_path_length: the number of actions of a shortest 4-neighbour path
            from ``start`` to ``goal``.
    """

    name: str
    rows: tuple[str, ...]
    chars: NDArray[np.str_]
    vibration: NDArray[np.str_]
    start: Cell
    goal: Cell
    shortest_path_length: int

    @property
    def height(self) -> int:
        """Number of rows."""
        return len(self.rows)

    @property
    def width(self) -> int:
        """Number of columns."""
        return len(self.rows[0])

    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)``."""
        return (self.height, self.width)

    @property
    def n_cells(self) -> int:
        """``height * width`` (walls included: the size of the flat observation)."""
        return self.height * self.width

    def in_bounds(self, cell: Cell) -> bool:
        """Whether ``cell`` lies inside the grid."""
        return 0 <= cell[0] < self.height and 0 <= cell[1] < self.width

    def is_wall(self, cell: Cell) -> bool:
        """Whether ``cell`` is a wall or outside the grid (moving there is a wall hit)."""
        return not self.in_bounds(cell) or self.rows[cell[0]][cell[1]] == "#"

    def index(self, cell: Cell) -> int:
        """Flat index ``row * width + col`` of ``cell``."""
        return cell[0] * self.width + cell[1]

    def cell(self, index: int) -> Cell:
        """The ``(row, col)`` of flat index ``index``."""
        row, col = divmod(int(index), self.width)
        return (row, col)

    def char_at(self, cell: Cell) -> str:
        """The layout character of ``cell``."""
        return self.rows[cell[0]][cell[1]]

    def vibration_at(self, cell: Cell) -> str:
        """The zone of ``cell`` (``"s"``, ``"m"``, ``"l"``, ``"p"``, ``"T"`` or ``"#"``)."""
        return str(self.vibration[cell])

    def step(self, cell: Cell, action: int) -> tuple[Cell, bool]:
        """Where ``action`` leads from ``cell``, and whether it hits a wall.

        A wall hit (a wall cell or the grid edge) leaves the agent in ``cell``.
        """
        dr, dc = ACTION_DELTAS[action]
        target = (cell[0] + dr, cell[1] + dc)
        if self.is_wall(target):
            return cell, True
        return target, False

    def free_mask(self) -> NDArray[np.bool_]:
        """Shape ``(height, width)``: True on non-wall cells."""
        return self.chars != "#"

    def cells_of(self, zone: str) -> list[Cell]:
        """All cells whose zone (see :attr:`vibration`) is ``zone``, in row-major order."""
        rr, cc = np.nonzero(self.vibration == zone)
        return [(int(r), int(c)) for r, c in zip(rr, cc, strict=True)]

    def zones(self) -> set[str]:
        """The set of zones present on free cells."""
        return {str(z) for z in np.unique(self.vibration) if z != "#"}

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Layout):
            return NotImplemented
        return self.rows == other.rows

    def __hash__(self) -> int:
        return hash(self.rows)

    def __repr__(self) -> str:
        return (
            f"Layout(name={self.name!r}, shape={self.shape}, start={self.start}, "
            f"goal={self.goal}, shortest_path_length={self.shortest_path_length})"
        )


def _split_rows(rows: Any, name: str) -> list[str]:
    if isinstance(rows, str):
        # A multi-line string: one row per non-blank line (surrounding blank lines dropped).
        lines = [line.strip() for line in rows.splitlines()]
        return [line for line in lines if line]
    if isinstance(rows, np.ndarray) or not isinstance(rows, Iterable):
        raise LayoutError(
            f"layout {name!r} must be a list of strings (or one multi-line string), "
            f"got {describe(rows)}"
        )
    out: list[str] = []
    for i, row in enumerate(rows):
        if not isinstance(row, str):
            raise LayoutError(f"layout {name!r}: row {i} must be a str, got {describe(row)}")
        out.append(row)
    return out


def _find_single(rows: Sequence[str], char: str, what: str, name: str) -> Cell:
    found = [(r, c) for r, row in enumerate(rows) for c, ch in enumerate(row) if ch == char]
    if not found:
        raise LayoutError(f"layout {name!r} has no {what} cell {char!r}")
    if len(found) > 1:
        where = "; ".join(_where(cell) for cell in found)
        raise LayoutError(
            f"layout {name!r} has {len(found)} {what} cells {char!r}, expected one: at {where}"
        )
    return found[0]


def _bfs(rows: Sequence[str], source: Cell) -> NDArray[np.int64]:
    height, width = len(rows), len(rows[0])
    # Plain lists while searching (numpy item access is slow), one array at the end.
    dist = [[-1] * width for _ in range(height)]
    if rows[source[0]][source[1]] != "#":
        dist[source[0]][source[1]] = 0
        queue: deque[Cell] = deque([source])
        while queue:
            r, c = queue.popleft()
            d = dist[r][c] + 1
            for dr, dc in ACTION_DELTAS:
                nr, nc = r + dr, c + dc
                if (
                    0 <= nr < height
                    and 0 <= nc < width
                    and rows[nr][nc] != "#"
                    and dist[nr][nc] < 0
                ):
                    dist[nr][nc] = d
                    queue.append((nr, nc))
    return np.array(dist, dtype=np.int64).reshape(height, width)


def parse_layout(rows: Any, *, name: str = "layout", allowed: str = GRID_CHARS) -> Layout:
    """Validate layout strings and build a :class:`Layout`.

    Args:
        rows: a sequence of equal-length strings, or one multi-line string (one row
            per non-blank line, surrounding whitespace stripped), or a :class:`Layout`
            (returned re-validated against ``allowed`` under ``name``).
        name: the layout's name, used in error messages.
        allowed: the characters permitted; a subset of ``"#SGsmlpT"`` containing
            ``S`` and ``G``. Default :data:`GRID_CHARS` (``"#SGsml"``); the noisy-TV
            environment uses :data:`NOISY_TV_CHARS`.

    Returns:
        The validated layout.

    Raises:
        LayoutError: empty layout, a non-string or empty row, ragged rows, an unknown
            character, zero or several starts or goals, or a goal the start cannot
            reach; the message names the row and column.
        ConfigError: ``name`` or ``allowed`` is malformed.

    Example:
        >>> lay = parse_layout(["#####", "#SmG#", "#####"], name="tiny")
        >>> lay.start, lay.goal, lay.shortest_path_length
        ((1, 1), (1, 3), 2)
    """
    if not isinstance(name, str):
        raise ConfigError(f"name must be a str, got {describe(name)}")
    if not isinstance(allowed, str) or not set(allowed) <= set(KNOWN_CHARS):
        raise ConfigError(
            f"allowed must be a str of characters from {KNOWN_CHARS!r}, got {allowed!r}"
        )
    if "S" not in allowed or "G" not in allowed:
        raise ConfigError(f"allowed must contain 'S' and 'G', got {allowed!r}")
    if isinstance(rows, Layout):
        rows = list(rows.rows)
    lines = _split_rows(rows, name)
    if not lines:
        raise LayoutError(f"layout {name!r} is empty: it has no rows")
    width = len(lines[0])
    if width == 0:
        raise LayoutError(f"layout {name!r}: row 0 is empty")
    for r, row in enumerate(lines):
        if len(row) != width:
            raise LayoutError(
                f"layout {name!r}: row {r} has length {len(row)}, expected {width} "
                f"(the length of row 0)"
            )
        for c, ch in enumerate(row):
            if ch not in allowed:
                raise LayoutError(
                    f"layout {name!r}: unknown character {ch!r} at {_where((r, c))} "
                    f"(allowed: {allowed!r})"
                )
    start = _find_single(lines, "S", "start", name)
    goal = _find_single(lines, "G", "goal", name)
    dist = _bfs(lines, start)
    if dist[goal] < 0:
        raise LayoutError(
            f"layout {name!r}: the goal at {_where(goal)} cannot be reached from the start "
            f"at {_where(start)}"
        )
    chars = np.array([list(row) for row in lines], dtype="<U1")
    vibration = chars.copy()
    vibration[(chars == "S") | (chars == "G")] = "s"
    chars.setflags(write=False)
    vibration.setflags(write=False)
    return Layout(
        name=name,
        rows=tuple(lines),
        chars=chars,
        vibration=vibration,
        start=start,
        goal=goal,
        shortest_path_length=int(dist[goal]),
    )


def as_layout(value: Any, *, name: str, allowed: str = GRID_CHARS) -> Layout:
    """:func:`parse_layout` for a constructor argument that may already be a Layout
    (a Layout keeps its own name and is re-checked against ``allowed``)."""
    if isinstance(value, Layout):
        return parse_layout(value.rows, name=value.name, allowed=allowed)
    return parse_layout(value, name=name, allowed=allowed)


def distance_map(layout: Layout, source: Cell | None = None) -> NDArray[np.int64]:
    """BFS distance (in actions) from ``source`` (default the start) to every cell.

    Returns:
        Shape ``(height, width)``, int64; -1 on walls and unreachable cells.
    """
    src = layout.start if source is None else (int(source[0]), int(source[1]))
    if not layout.in_bounds(src):
        raise ConfigError(f"source must lie inside the {layout.shape} grid, got {source!r}")
    return _bfs(layout.rows, src)


def shortest_path(layout: Layout) -> list[Cell]:
    """One shortest path from start to goal, as the list of cells visited.

    Ties are broken by the action order (up, right, down, left) at each step, so
    the result is deterministic.

    Returns:
        ``shortest_path_length + 1`` cells, the start first and the goal last.
    """
    to_goal = _bfs(layout.rows, layout.goal)
    path = [layout.start]
    cell = layout.start
    while cell != layout.goal:
        for action in range(4):
            nxt, hit = layout.step(cell, action)
            if not hit and to_goal[nxt] == to_goal[cell] - 1:
                cell = nxt
                break
        path.append(cell)
    return path


def shortest_paths(layout: Layout, *, limit: int = 10_000) -> list[list[Cell]]:
    """Every shortest path from start to goal.

    Args:
        layout: the layout.
        limit: the most paths to enumerate; more raise a ConfigError (open grids
            have exponentially many shortest paths).

    Returns:
        The paths, each as in :func:`shortest_path`, in lexicographic action order.
    """
    if isinstance(limit, bool) or not isinstance(limit, int) or limit < 1:
        raise ConfigError(f"limit must be an integer >= 1, got {describe(limit)}")
    to_goal = _bfs(layout.rows, layout.goal)
    paths: list[list[Cell]] = []

    def extend(path: list[Cell]) -> None:
        cell = path[-1]
        if cell == layout.goal:
            if len(paths) >= limit:
                raise ConfigError(f"limit: layout {layout.name!r} has more than {limit} paths")
            paths.append(list(path))
            return
        for action in range(4):
            nxt, hit = layout.step(cell, action)
            if not hit and to_goal[nxt] == to_goal[cell] - 1:
                path.append(nxt)
                extend(path)
                path.pop()

    extend([layout.start])
    return paths


def is_path(layout: Layout, path: Sequence[Cell]) -> bool:
    """Whether ``path`` goes from start to goal through free, 4-adjacent cells."""
    if len(path) == 0 or tuple(path[0]) != layout.start or tuple(path[-1]) != layout.goal:
        return False
    for a, b in itertools.pairwise(path):
        if layout.is_wall((int(b[0]), int(b[1]))) or abs(a[0] - b[0]) + abs(a[1] - b[1]) != 1:
            return False
    return True


def path_actions(path: Sequence[Cell]) -> list[int]:
    """The actions (0 up, 1 right, 2 down, 3 left) that walk ``path``.

    Raises:
        ConfigError: two consecutive cells are not 4-neighbours.
    """
    actions = []
    for i, (a, b) in enumerate(itertools.pairwise(path)):
        delta = (b[0] - a[0], b[1] - a[1])
        if delta not in ACTION_DELTAS:
            raise ConfigError(f"path: cells {i} {tuple(a)} and {i + 1} {tuple(b)} are not adjacent")
        actions.append(ACTION_DELTAS.index(delta))
    return actions


def vibration_runs(layout: Layout, path: Sequence[Cell]) -> list[tuple[str, int]]:
    """Run-length encoding of the zones along ``path``.

    Returns:
        ``[(zone, number of consecutive cells), ...]``, e.g. ``[("s", 3), ("m", 14), ("s", 3)]``.
    """
    runs: list[tuple[str, int]] = []
    for cell in path:
        zone = layout.vibration_at((int(cell[0]), int(cell[1])))
        if runs and runs[-1][0] == zone:
            runs[-1] = (zone, runs[-1][1] + 1)
        else:
            runs.append((zone, 1))
    return runs


def vibration_changes(layout: Layout, path: Sequence[Cell]) -> int:
    """How many times the zone changes between consecutive cells of ``path``."""
    return max(len(vibration_runs(layout, path)) - 1, 0)


def render(
    layout: Layout,
    *,
    path: Sequence[Cell] | None = None,
    agent: Cell | None = None,
    legend: bool = True,
) -> str:
    """ASCII picture of ``layout``.

    Args:
        layout: the layout.
        path: cells to mark with ``*`` (start and goal keep their letters).
        agent: a cell to mark with ``A``.
        legend: append a legend of the characters used (and the path's zones).

    Returns:
        The picture, rows separated by newlines (no trailing newline).
    """
    grid = [list(row) for row in layout.rows]
    if path is not None:
        for r, c in path:
            if grid[r][c] not in "SG":
                grid[r][c] = "*"
    if agent is not None:
        grid[agent[0]][agent[1]] = "A"
    lines = ["".join(row) for row in grid]
    if legend:
        used = [ch for ch in KNOWN_CHARS if any(ch in row for row in layout.rows)]
        lines.append("")
        lines.extend(f"  {ch}  {_CHAR_MEANING[ch]}" for ch in used)
        if path is not None:
            runs = " -> ".join(f"{z} x{n}" for z, n in vibration_runs(layout, path))
            lines.append(f"  *  path of {len(path) - 1} actions; zones along it: {runs}")
        if agent is not None:
            lines.append("  A  agent")
    return "\n".join(lines)


# --------------------------------------------------------------------------------------
# The constraints of a dynamic pair (paper Sec. 4.2, Table 6; docs/environments.md)
# --------------------------------------------------------------------------------------


def _on_shortest(layout: Layout) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    """BFS distances from the start, and the mask of cells on some shortest path."""
    from_start = _bfs(layout.rows, layout.start)
    to_goal = _bfs(layout.rows, layout.goal)
    total = int(from_start[layout.goal])
    mask = (from_start >= 0) & (to_goal >= 0) & (from_start + to_goal == total)
    return from_start, mask


def _dag_successors(
    layout: Layout, dist: NDArray[np.int64], mask: NDArray[np.bool_], cell: Cell
) -> Iterator[Cell]:
    """The next cells of ``cell`` on shortest paths (4-neighbours one step further)."""
    for dr, dc in ACTION_DELTAS:
        nxt = (cell[0] + dr, cell[1] + dc)
        if layout.in_bounds(nxt) and mask[nxt] and dist[nxt] == dist[cell] + 1:
            yield nxt


def _min_changes_on_shortest(
    layout: Layout, dist: NDArray[np.int64], mask: NDArray[np.bool_]
) -> int:
    """The fewest zone changes along any shortest path (dynamic programming on the DAG)."""
    best = {layout.start: 0}
    order = sorted(((int(dist[r, c]), (r, c)) for r, c in zip(*np.nonzero(mask), strict=True)))
    for _, cell in order:
        if cell not in best:
            continue
        for nxt in _dag_successors(layout, dist, mask, cell):
            cost = best[cell] + int(layout.vibration[cell] != layout.vibration[nxt])
            if cost < best.get(nxt, cost + 1):
                best[nxt] = cost
    return best[layout.goal]


def _open_shortest_path(
    layout: Layout, other: Layout, dist: NDArray[np.int64], mask: NDArray[np.bool_]
) -> list[Cell] | None:
    """A shortest path of ``layout`` whose cells are all free in ``other``, or None."""
    parent: dict[Cell, Cell | None] = {layout.start: None}
    queue: deque[Cell] = deque([layout.start])
    while queue:
        cell = queue.popleft()
        if cell == layout.goal:
            path = [cell]
            while (prev := parent[path[-1]]) is not None:
                path.append(prev)
            return path[::-1]
        for nxt in _dag_successors(layout, dist, mask, cell):
            if nxt not in parent and not other.is_wall(nxt):
                parent[nxt] = cell
                queue.append(nxt)
    return None


def _reachable_zones(layout: Layout) -> set[str]:
    dist = _bfs(layout.rows, layout.start)
    return {str(z) for z in np.unique(layout.vibration[dist >= 0])}


def dynamic_pair_problems(a: Layout, b: Layout, *, shortest: int | None = 19) -> list[str]:
    """Every constraint of a dynamic pair (layout ``a``, then ``b``) that fails, in words.

    The constraints (paper Section 4.2 and Table 6, as ``docs/environments.md`` reads them):

    1. both layouts have the same shape and a wall border on all four sides;
    2. the three vibration types ``s``, ``m``, ``l`` occur on cells reachable from the
       start, in each layout;
    3. ``S`` and ``G`` are in the same cells in both;
    4. the shortest route has ``shortest`` actions in both (None: equal lengths);
    5. the zone changes at least twice along **every** shortest route of each layout;
    6. ``b`` closes every shortest route of ``a`` (each has a cell that is a wall in b);
    7. ``a`` has no path that is one of ``b``'s shortest routes (each has a wall in a).

    Shortest routes are never enumerated: 5 to 7 are decided on the directed graph of
    shortest-path moves, so open layouts with many shortest routes cost no more.

    Returns:
        One message per failed constraint, empty when the pair is valid.
    """
    if not isinstance(a, Layout) or not isinstance(b, Layout):
        raise ConfigError(f"a and b must be Layouts, got {describe(a)} and {describe(b)}")
    if shortest is not None and (isinstance(shortest, bool) or not isinstance(shortest, int)):
        raise ConfigError(f"shortest must be an int or None, got {describe(shortest)}")
    if a.shape != b.shape:
        return [f"the layouts have different shapes {a.shape} and {b.shape}"]
    problems: list[str] = []
    for lay, label in ((a, "a"), (b, "b")):
        border = lay.rows[0] + lay.rows[-1] + "".join(row[0] + row[-1] for row in lay.rows)
        if set(border) != {"#"}:
            problems.append(f"layout {label} ({lay.name!r}) is not walled on all sides")
        missing = sorted({"s", "m", "l"} - _reachable_zones(lay))
        if missing:
            problems.append(
                f"layout {label} ({lay.name!r}) has no reachable cell of zone(s) {missing}"
            )
    if (a.start, a.goal) != (b.start, b.goal):
        problems.append(
            f"S and G differ: a has S {a.start}, G {a.goal}; b has S {b.start}, G {b.goal}"
        )
        return problems
    want = a.shortest_path_length if shortest is None else shortest
    dag = {"a": _on_shortest(a), "b": _on_shortest(b)}
    for lay, label in ((a, "a"), (b, "b")):
        if lay.shortest_path_length != want:
            problems.append(
                f"layout {label} ({lay.name!r}) has a shortest route of "
                f"{lay.shortest_path_length} actions, expected {want}"
            )
        changes = _min_changes_on_shortest(lay, *dag[label])
        if changes < 2:
            problems.append(
                f"layout {label} ({lay.name!r}) has a shortest route along which the zone "
                f"changes only {changes} time(s), expected at least 2"
            )
    for lay, other, label, what in ((a, b, "a", "b does not close"), (b, a, "b", "a already has")):
        path = _open_shortest_path(lay, other, *dag[label])
        if path is not None:
            problems.append(f"{what} the shortest route {path} of {lay.name!r}")
    return problems


def check_dynamic_pair(a: Layout, b: Layout, *, shortest: int | None = 19) -> None:
    """Raise unless ``(a, b)`` satisfies every constraint of :func:`dynamic_pair_problems`.

    The same checker validates the default pair, the hand-made variants and every pair of
    :func:`generate_dynamic_pair`.

    Raises:
        LayoutError: the message lists every failed constraint.
    """
    problems = dynamic_pair_problems(a, b, shortest=shortest)
    if problems:
        raise LayoutError(
            f"({a.name!r}, {b.name!r}) is not a valid dynamic pair: " + "; ".join(problems)
        )


def generate_dynamic_pair(
    seed: int, *, shape: tuple[int, int] = (12, 13), shortest: int = 19
) -> tuple[Layout, Layout]:
    """A random valid dynamic pair: see :func:`sgeval.envs.generate.generate_dynamic_pair`."""
    # Deferred import: the generator builds on this module.
    from sgeval.envs.generate import generate_dynamic_pair as generate

    return generate(seed, shape=shape, shortest=shortest)


# --------------------------------------------------------------------------------------
# Default layouts. Designed from the paper's stated constraints before any method was run
# on them (docs/environments.md); do not edit them to move a result.
# --------------------------------------------------------------------------------------

#: VibrationCorridor default (paper Sec. 4.1; Fig. 8 is missing): S, 14 small, 15 medium,
#: 15 large, G. Each vibration type ends exactly 15 of the 46 actions (G is small).
CORRIDOR_DEFAULT: str = "S" + "s" * 14 + "m" * 15 + "l" * 15 + "G"

#: VibrationGrid layout "a" (trials 1-400). Shortest route (19 actions, unique): along the
#: top corridor and down the right corridor, zones s -> m -> s. The bottom corridor is
#: closed at row 10, column 5.
GRID_LAYOUT_A: tuple[str, ...] = (
    "#############",
    "#Sssmmmmmmmm#",
    "#sss###l###m#",
    "#sss###l###m#",
    "#m#####l###m#",
    "#m#llllll##m#",
    "#mlllllll##m#",
    "#m#llllll##m#",
    "#m#######sss#",
    "#m#######sss#",
    "#mmmm#mmmssG#",
    "#############",
)

#: VibrationGrid layout "b" (from trial 401): the right corridor is closed at row 4,
#: column 11 and the bottom corridor is opened, so the shortest route (19 actions, unique)
#: goes down the left corridor and along the bottom, zones s -> m -> s.
GRID_LAYOUT_B: tuple[str, ...] = (
    "#############",
    "#Sssmmmmmmmm#",
    "#sss###l###m#",
    "#sss###l###m#",
    "#m#####l#####",
    "#m#llllll##m#",
    "#mlllllll##m#",
    "#m#llllll##m#",
    "#m#######sss#",
    "#m#######sss#",
    "#mmmmmmmmssG#",
    "#############",
)

#: NoisyTVGrid default: a start room (calm), a noisy-TV room behind a door just north of
#: the start room (a dead end), a hall with the learnable periodic signal, a calm goal room.
NOISY_TV_DEFAULT: tuple[str, ...] = (
    "############",
    "#TTT#ssssGs#",
    "#TTT#ssssss#",
    "#TTT#ssssss#",
    "##s######pp#",
    "#sss#pppppp#",
    "#Sss#pppppp#",
    "#sssppppppp#",
    "#sss#pppppp#",
    "############",
)

# --------------------------------------------------------------------------------------
# Hand-made variants of the dynamic pair, each testing one plausible difference from the
# paper's missing Figure 11 (docs/environments.md). Pairs (layout a rows, layout b rows).
# --------------------------------------------------------------------------------------


def _with_cells(rows: tuple[str, ...], changes: dict[Cell, str]) -> tuple[str, ...]:
    """``rows`` with the characters of some cells replaced (variants of a layout)."""
    grid = [list(row) for row in rows]
    for (r, c), ch in changes.items():
        grid[r][c] = ch
    return tuple("".join(row) for row in grid)


#: The default pair, except that b's new route (the bottom corridor, row 10, columns 2-8)
#: is solid wall in a: no dead-end stubs lead to it, so of the seven cells b opens only the
#: two ends touch a free cell of a (at least one must: docs/environments.md).
GRID_VARIANT_NEVER_WALL: tuple[tuple[str, ...], tuple[str, ...]] = (
    _with_cells(GRID_LAYOUT_A, {(10, c): "#" for c in range(2, 9)}),
    GRID_LAYOUT_B,
)

#: Layout a of :data:`GRID_VARIANT_CORRIDOR_START`.
_CORRIDOR_START_A: tuple[str, ...] = (
    "#############",
    "#mmmmmSmmmmm#",
    "#m#########m#",
    "#m#########m#",
    "#m#llllll##m#",
    "#mlllllll##m#",
    "#m#llllll##m#",
    "#m#########m#",
    "#m###sss###m#",
    "#m###sss###m#",
    "#mmm#sGsmmmm#",
    "#############",
)

#: The start is one corridor cell (top row, centre) between two medium corridors, not a
#: room; G sits in a small goal room at the bottom centre. a's route goes right and down
#: (b closes it at row 6, column 11); b's goes left and down (a closes it at row 10,
#: column 4). A large-vibration hall hangs off the left corridor (door at row 5, column 2).
GRID_VARIANT_CORRIDOR_START: tuple[tuple[str, ...], tuple[str, ...]] = (
    _CORRIDOR_START_A,
    _with_cells(_CORRIDOR_START_A, {(6, 11): "#", (10, 4): "m"}),
)
