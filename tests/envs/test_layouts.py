"""Layouts: parsing, validation errors, paths, rendering, and the default-layout constraints."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sgeval.envs.layouts import (
    CORRIDOR_DEFAULT,
    GRID_CHARS,
    GRID_LAYOUT_A,
    GRID_LAYOUT_B,
    NOISY_TV_CHARS,
    NOISY_TV_DEFAULT,
    Layout,
    LayoutError,
    as_layout,
    distance_map,
    is_path,
    parse_layout,
    path_actions,
    render,
    shortest_path,
    shortest_paths,
    vibration_changes,
    vibration_runs,
)
from sgeval.errors import ConfigError

TINY = ["#####", "#SmG#", "#####"]

# ---------------------------------------------------------------------------------------
# Parsing: known answers
# ---------------------------------------------------------------------------------------


def test_parse_known_answer() -> None:
    lay = parse_layout(["######", "#Ssml#", "#lmsG#", "######"], name="k")
    assert lay.name == "k"
    assert lay.shape == (4, 6)
    assert (lay.height, lay.width, lay.n_cells) == (4, 6, 24)
    assert lay.start == (1, 1)
    assert lay.goal == (2, 4)
    assert lay.shortest_path_length == 4
    assert lay.chars.dtype == np.dtype("<U1")
    assert lay.chars[1, 3] == "m"
    # S and G are small vibration; walls stay "#".
    assert lay.vibration[1, 1] == "s" and lay.vibration[2, 4] == "s"
    assert lay.vibration[0, 0] == "#"
    assert lay.vibration_at((2, 1)) == "l"
    assert lay.zones() == {"s", "m", "l"}
    assert lay.cells_of("l") == [(1, 4), (2, 1)]


def test_layout_arrays_are_read_only() -> None:
    lay = parse_layout(TINY)
    with pytest.raises(ValueError, match="read-only"):
        lay.chars[1, 1] = "#"
    with pytest.raises(ValueError, match="read-only"):
        lay.vibration[1, 1] = "l"


def test_index_cell_roundtrip_and_bounds() -> None:
    lay = parse_layout(GRID_LAYOUT_A)
    for index in range(lay.n_cells):
        assert lay.index(lay.cell(index)) == index
    assert lay.index((2, 3)) == 2 * 13 + 3
    assert lay.is_wall((0, 0)) and lay.is_wall((-1, 1)) and lay.is_wall((1, 13))
    assert not lay.is_wall((1, 1))
    assert int(lay.free_mask().sum()) == sum(len(row) - row.count("#") for row in GRID_LAYOUT_A)


def test_step_moves_and_wall_hits() -> None:
    lay = parse_layout(TINY)
    assert lay.step((1, 1), 1) == ((1, 2), False)
    assert lay.step((1, 1), 0) == ((1, 1), True)  # wall above
    assert lay.step((1, 1), 3) == ((1, 1), True)  # wall left
    open_lay = parse_layout(["SG"])
    assert open_lay.step((0, 0), 3) == ((0, 0), True)  # the grid edge is a wall


def test_multiline_string_and_layout_inputs() -> None:
    text = """
        #####
        #SmG#
        #####
    """
    lay = parse_layout(text, name="t")
    assert lay == parse_layout(TINY)
    assert hash(lay) == hash(parse_layout(TINY))
    again = parse_layout(lay, name="again")
    assert again.rows == lay.rows and again.name == "again"
    assert as_layout(lay, name="ignored").name == "t"
    assert "Layout(name='t'" in repr(lay)
    assert lay != "not a layout"


def test_layout_with_tv_chars_rejected_by_grid_charset() -> None:
    lay = parse_layout(NOISY_TV_DEFAULT, name="tv", allowed=NOISY_TV_CHARS)
    with pytest.raises(LayoutError, match=r"unknown character 'T' at row 1, column 1"):
        as_layout(lay, name="x", allowed=GRID_CHARS)


# ---------------------------------------------------------------------------------------
# Validation errors: each names the row and column (or the field)
# ---------------------------------------------------------------------------------------


def test_layout_error_is_config_error() -> None:
    assert issubclass(LayoutError, ConfigError)
    assert issubclass(LayoutError, ValueError)


@pytest.mark.parametrize(
    ("rows", "pattern"),
    [
        (["#####", "#SmG#", "####"], r"layout 'bad': row 2 has length 4, expected 5"),
        (["#####", "#SxG#", "#####"], r"unknown character 'x' at row 1, column 2"),
        (["#####", "#smG#", "#####"], r"has no start cell 'S'"),
        (["#####", "#SmS#", "#G###"], r"2 start cells 'S'.*row 1, column 1.*row 1, column 3"),
        (["#####", "#Sms#", "#####"], r"has no goal cell 'G'"),
        (["#G###", "#SmG#", "#####"], r"2 goal cells 'G'.*row 0, column 1.*row 1, column 3"),
        (
            ["#####", "#S#G#", "#####"],
            r"goal at row 1, column 3 cannot be reached from the start at row 1, column 1",
        ),
        ([], r"layout 'bad' is empty"),
        ("", r"layout 'bad' is empty"),
        ([""], r"row 0 is empty"),
        (["#####", 5, "#####"], r"row 1 must be a str, got 5"),
        (5, r"layout 'bad' must be a list of strings"),
        (np.array(["SG"]), r"layout 'bad' must be a list of strings"),
    ],
)
def test_layout_errors_name_row_and_column(rows: object, pattern: str) -> None:
    with pytest.raises(LayoutError, match=pattern):
        parse_layout(rows, name="bad")


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"name": 3}, "name"),
        ({"allowed": "#SGx"}, "allowed"),
        ({"allowed": "#Gsml"}, "allowed"),
        ({"allowed": 5}, "allowed"),
    ],
)
def test_parse_bad_arguments(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        parse_layout(TINY, **kwargs)  # type: ignore[arg-type]


def test_parse_allows_tv_chars_only_when_asked() -> None:
    rows = ["######", "#STpG#", "######"]
    with pytest.raises(LayoutError, match=r"unknown character 'T' at row 1, column 2"):
        parse_layout(rows)
    assert parse_layout(rows, allowed=NOISY_TV_CHARS).zones() == {"s", "T", "p"}


# ---------------------------------------------------------------------------------------
# Paths
# ---------------------------------------------------------------------------------------


def test_shortest_path_known_answer() -> None:
    lay = parse_layout(["#####", "#Ssm#", "#ll##", "#mmG#", "#####"])
    assert lay.shortest_path_length == 4
    paths = shortest_paths(lay)
    assert paths == [
        [(1, 1), (1, 2), (2, 2), (3, 2), (3, 3)],
        [(1, 1), (2, 1), (2, 2), (3, 2), (3, 3)],
        [(1, 1), (2, 1), (3, 1), (3, 2), (3, 3)],
    ]
    # Ties are broken by the action order (up, right, down, left): right first here.
    assert shortest_path(lay) == paths[0]
    assert vibration_runs(lay, paths[0]) == [("s", 2), ("l", 1), ("m", 1), ("s", 1)]
    assert vibration_changes(lay, paths[0]) == 3
    assert path_actions(paths[0]) == [1, 2, 2, 1]


def test_distance_map() -> None:
    lay = parse_layout(TINY)
    dist = distance_map(lay)
    assert dist[1, 1] == 0 and dist[1, 3] == 2 and dist[0, 0] == -1
    assert distance_map(lay, (1, 3))[1, 1] == 2
    with pytest.raises(ConfigError, match="source"):
        distance_map(lay, (5, 5))


def test_is_path() -> None:
    lay = parse_layout(TINY)
    assert is_path(lay, [(1, 1), (1, 2), (1, 3)])
    assert not is_path(lay, [(1, 1), (1, 3)])  # not adjacent
    assert not is_path(lay, [(1, 2), (1, 3)])  # does not begin at S
    assert not is_path(lay, [(1, 1), (0, 1), (1, 1), (1, 2), (1, 3)])  # through a wall
    assert not is_path(lay, [])


def test_path_actions_rejects_jumps() -> None:
    with pytest.raises(ConfigError, match=r"path: cells 0 \(1, 1\) and 1 \(1, 3\)"):
        path_actions([(1, 1), (1, 3)])


def test_shortest_paths_limit() -> None:
    open_field = parse_layout(["Sssss", "sssss", "sssss", "ssssG"])
    assert len(shortest_paths(open_field)) == 35  # C(7, 3)
    with pytest.raises(ConfigError, match="limit"):
        shortest_paths(open_field, limit=10)
    with pytest.raises(ConfigError, match="limit"):
        shortest_paths(open_field, limit=0)


@st.composite
def random_layouts(draw: st.DrawFn) -> list[str]:
    height = draw(st.integers(1, 6))
    width = draw(st.integers(2, 7))
    cells = draw(
        st.lists(st.sampled_from("#sml"), min_size=height * width, max_size=height * width)
    )
    positions = draw(
        st.lists(st.integers(0, height * width - 1), min_size=2, max_size=2, unique=True)
    )
    cells[positions[0]] = "S"
    cells[positions[1]] = "G"
    return ["".join(cells[r * width : (r + 1) * width]) for r in range(height)]


@settings(max_examples=60, deadline=None)
@given(random_layouts())
def test_paths_property(rows: list[str]) -> None:
    try:
        lay = parse_layout(rows)
    except LayoutError as exc:
        assert "cannot be reached" in str(exc)
        return
    path = shortest_path(lay)
    assert len(path) - 1 == lay.shortest_path_length
    assert is_path(lay, path)
    paths = shortest_paths(lay, limit=100_000)
    assert path in paths
    assert all(len(p) == len(path) and is_path(lay, p) for p in paths)
    assert len({tuple(p) for p in paths}) == len(paths)
    # Walking the actions with Layout.step reproduces the path without wall hits.
    cell = lay.start
    for action, expected in zip(path_actions(path), path[1:], strict=True):
        cell, hit = lay.step(cell, action)
        assert not hit and cell == expected
    # BFS distances are consistent with the path.
    dist = distance_map(lay)
    assert [int(dist[c]) for c in path] == list(range(len(path)))


def test_render() -> None:
    lay = parse_layout(TINY, name="tiny")
    assert render(lay, legend=False) == "\n".join(TINY)
    with_path = render(lay, path=shortest_path(lay))
    assert with_path.splitlines()[1] == "#S*G#"
    assert "m  medium vibration" in with_path
    assert "path of 2 actions; zones along it: s x1 -> m x1 -> s x1" in with_path
    assert render(lay, agent=(1, 2), legend=False).splitlines()[1] == "#SAG#"


# ---------------------------------------------------------------------------------------
# Default layouts: the paper's constraints (Sections 4.1-4.2), checked automatically
# ---------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def grid_a() -> Layout:
    return parse_layout(GRID_LAYOUT_A, name="a")


@pytest.fixture(scope="module")
def grid_b() -> Layout:
    return parse_layout(GRID_LAYOUT_B, name="b")


def _walled(lay: Layout) -> bool:
    return (
        set(lay.rows[0]) == {"#"}
        and set(lay.rows[-1]) == {"#"}
        and all(row[0] == "#" and row[-1] == "#" for row in lay.rows)
    )


def test_grid_defaults_shape_border_and_zones(grid_a: Layout, grid_b: Layout) -> None:
    assert grid_a.shape == grid_b.shape
    assert _walled(grid_a) and _walled(grid_b)
    interior = (grid_a.height - 2, grid_a.width - 2)
    assert min(interior) >= 8 and max(interior) <= 12
    assert grid_a.zones() == {"s", "m", "l"} and grid_b.zones() == {"s", "m", "l"}
    assert grid_a.start == grid_b.start and grid_a.goal == grid_b.goal


def test_grid_defaults_shortest_path_is_19(grid_a: Layout, grid_b: Layout) -> None:
    assert grid_a.shortest_path_length == 19
    assert grid_b.shortest_path_length == 19


def test_grid_defaults_vibration_changes_twice(grid_a: Layout, grid_b: Layout) -> None:
    for lay in (grid_a, grid_b):
        for path in shortest_paths(lay):
            assert vibration_changes(lay, path) >= 2
            # The documented sequence: small -> medium -> small.
            assert [zone for zone, _ in vibration_runs(lay, path)] == ["s", "m", "s"]


def test_grid_change_moves_the_best_route(grid_a: Layout, grid_b: Layout) -> None:
    paths_a = shortest_paths(grid_a)
    paths_b = shortest_paths(grid_b)
    # a's shortest routes are blocked in b, and b has its own 19-action route.
    assert all(not is_path(grid_b, p) for p in paths_a)
    assert all(is_path(grid_b, p) and len(p) - 1 == 19 for p in paths_b)
    assert {tuple(p) for p in paths_a}.isdisjoint({tuple(p) for p in paths_b})
    # The change is symmetric: b's route is closed in a.
    assert all(not is_path(grid_a, p) for p in paths_b)


def test_grid_change_is_two_cells(grid_a: Layout, grid_b: Layout) -> None:
    diff = np.argwhere(grid_a.chars != grid_b.chars)
    assert [tuple(int(v) for v in d) for d in diff] == [(4, 11), (10, 5)]


def test_grid_defaults_have_route_choices(grid_a: Layout, grid_b: Layout) -> None:
    # Besides the 19-action route, the large-vibration hall joins the left corridor (door at
    # row 6, column 2) and the top corridor (door at row 3, column 7): the best route
    # through both doors is 29 actions in a (left, hall, top) and 31 in b (top, hall, left).
    left, top = (6, 2), (3, 7)
    for lay, first, second, expected in ((grid_a, left, top, 29), (grid_b, top, left, 31)):
        assert lay.vibration_at(left) == "l" and lay.vibration_at(top) == "l"
        via = (
            distance_map(lay)[first]
            + distance_map(lay, first)[second]
            + distance_map(lay, lay.goal)[second]
        )
        assert int(via) == expected


def test_corridor_default() -> None:
    lay = parse_layout([CORRIDOR_DEFAULT], name="corridor")
    assert lay.height == 1
    assert lay.start == (0, 0) and lay.goal == (0, lay.width - 1)
    path = shortest_path(lay)
    assert vibration_runs(lay, path) == [("s", 15), ("m", 15), ("l", 15), ("s", 1)]
    # Each vibration type ends 15 of the 45 actions (the last action ends on G, small).
    ends = [lay.vibration_at(c) for c in path[1:]]
    assert {z: ends.count(z) for z in "sml"} == {"s": 15, "m": 15, "l": 15}


def test_noisy_tv_default() -> None:
    lay = parse_layout(NOISY_TV_DEFAULT, name="tv", allowed=NOISY_TV_CHARS)
    assert _walled(lay)
    assert lay.zones() == {"s", "p", "T"}
    tv = lay.cells_of("T")
    assert len(tv) == 9
    paths = shortest_paths(lay)
    assert lay.shortest_path_length == 15
    for path in paths:
        # Off the route: no shortest path touches the TV; every one crosses the learnable hall.
        assert not set(path) & set(tv)
        assert [zone for zone, _ in vibration_runs(lay, path)] == ["s", "p", "s"]
    # Tempting: the TV room's first cell is 4 actions from the start.
    dist = distance_map(lay)
    assert min(int(dist[c]) for c in tv) == 4
    # A dead end: removing the TV room leaves the route length unchanged.
    no_tv = [row.replace("T", "#") for row in NOISY_TV_DEFAULT]
    assert parse_layout(no_tv, allowed=NOISY_TV_CHARS).shortest_path_length == 15
