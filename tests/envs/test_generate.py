"""The dynamic-pair checker, the generated family and the hand-made variants."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from sgeval.envs import VibrationGrid
from sgeval.envs.generate import (
    NAMED_PAIRS,
    canonical_pair_name,
    dynamic_pair,
    family_stats,
    main,
    pair_stats,
    stats_markdown,
)
from sgeval.envs.layouts import (
    GRID_LAYOUT_A,
    GRID_LAYOUT_B,
    GRID_VARIANT_CORRIDOR_START,
    GRID_VARIANT_NEVER_WALL,
    Layout,
    LayoutError,
    check_dynamic_pair,
    distance_map,
    dynamic_pair_problems,
    generate_dynamic_pair,
    is_path,
    parse_layout,
    shortest_paths,
    vibration_changes,
    vibration_runs,
)
from sgeval.errors import ConfigError


def _pair(rows: tuple[tuple[str, ...], tuple[str, ...]]) -> tuple[Layout, Layout]:
    return parse_layout(rows[0], name="a"), parse_layout(rows[1], name="b")


def independent_problems(a: Layout, b: Layout, shortest: int = 19) -> list[str]:
    """The pair constraints by brute force: every shortest route enumerated."""
    out = []
    for lay in (a, b):
        border = lay.rows[0] + lay.rows[-1] + "".join(r[0] + r[-1] for r in lay.rows)
        if set(border) != {"#"}:
            out.append("border")
        reach = distance_map(lay) >= 0
        if {str(z) for z in np.unique(lay.vibration[reach])} != {"s", "m", "l"}:
            out.append("zones")
        if lay.shortest_path_length != shortest:
            out.append("length")
    if (a.start, a.goal) != (b.start, b.goal):
        out.append("S/G")
    paths_a = shortest_paths(a, limit=200_000)
    paths_b = shortest_paths(b, limit=200_000)
    if any(vibration_changes(lay, p) < 2 for lay, ps in ((a, paths_a), (b, paths_b)) for p in ps):
        out.append("changes")
    if any(is_path(b, p) for p in paths_a):
        out.append("b keeps a route of a")
    if any(is_path(a, p) for p in paths_b):
        out.append("a has a route of b")
    return out


# -- the checker ------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(NAMED_PAIRS))
def test_named_pairs_pass_both_checkers(name: str) -> None:
    a, b = dynamic_pair(name)
    check_dynamic_pair(a, b)
    assert independent_problems(a, b) == []
    assert a.name == f"{name}-a" and b.name == f"{name}-b"


def test_checker_rejects_each_broken_constraint() -> None:
    a, b = _pair((GRID_LAYOUT_A, GRID_LAYOUT_B))
    # The same layout twice: neither closure holds.
    problems = dynamic_pair_problems(a, a)
    assert len(problems) == 2
    assert "does not close" in problems[0] and "already has" in problems[1]
    with pytest.raises(LayoutError, match="not a valid dynamic pair"):
        check_dynamic_pair(a, a)
    # A wrong route length is named with both numbers.
    assert any("19 actions, expected 21" in p for p in dynamic_pair_problems(a, b, shortest=21))
    assert dynamic_pair_problems(a, b, shortest=None) == []
    # No large vibration reachable: wall off the hall's doors.
    no_hall = [row.replace("l", "#") for row in GRID_LAYOUT_A]
    assert any("zone(s) ['l']" in p for p in dynamic_pair_problems(parse_layout(no_hall), b))
    # Routes along which the zone never changes (corridors made small).
    calm = [row.replace("m", "s") for row in GRID_LAYOUT_A]
    calm_b = [row.replace("m", "s") for row in GRID_LAYOUT_B]
    msgs = dynamic_pair_problems(parse_layout(calm), parse_layout(calm_b))
    assert sum("changes only 0 time(s)" in p for p in msgs) == 2
    # An open border.
    leaky = list(GRID_LAYOUT_A)
    leaky[5] = "m" + leaky[5][1:]
    assert any("not walled" in p for p in dynamic_pair_problems(parse_layout(leaky), b))
    # A moved goal.
    moved = [row.replace("G", "s") for row in GRID_LAYOUT_B]
    moved[9] = moved[9][:11] + "G" + moved[9][12:]
    assert any("S and G differ" in p for p in dynamic_pair_problems(a, parse_layout(moved)))
    with pytest.raises(ConfigError, match="Layouts"):
        dynamic_pair_problems(GRID_LAYOUT_A, b)  # type: ignore[arg-type]


# -- the generator ----------------------------------------------------------------------------
def bfs_problems(a: Layout, b: Layout, shortest: int = 19) -> list[str]:
    """The route constraints by plain BFS on derived grids (no shortest-path graph).

    S and G are small, so a route with fewer than two zone changes is all small: it
    exists among the shortest routes iff the small cells alone join S to G in
    ``shortest`` actions. A shortest route of one layout that is open in the other is a
    route of ``shortest`` actions through the cells free in both.
    """
    out = []
    for lay in (a, b):
        calm = ["".join(ch if ch in "#SGs" else "#" for ch in row) for row in lay.rows]
        dist = distance_map(parse_layout(calm) if _joined(calm) else lay)
        if _joined(calm) and int(dist[lay.goal]) <= shortest:
            out.append("a shortest route stays small")
    both = [
        "".join("#" if "#" in (x, y) else x for x, y in zip(ra, rb, strict=True))
        for ra, rb in zip(a.rows, b.rows, strict=True)
    ]
    if _joined(both) and parse_layout(both).shortest_path_length <= shortest:
        out.append("a shortest route is open in both")
    return out


def _joined(rows: list[str]) -> bool:
    try:
        parse_layout(rows)
    except LayoutError:
        return False
    return True


def test_generated_pairs_valid_for_1000_seeds() -> None:
    for seed in range(1000):
        a, b = generate_dynamic_pair(seed)
        assert a.shape == b.shape == (12, 13)
        assert dynamic_pair_problems(a, b) == [], seed
        assert bfs_problems(a, b) == [], seed
        assert (a.shortest_path_length, b.shortest_path_length) == (19, 19)
        assert (a.start, a.goal) == (b.start, b.goal)
        if seed < 100:  # every shortest route enumerated (slower)
            assert independent_problems(a, b) == [], seed


def test_bfs_check_catches_broken_pairs() -> None:
    a, b = _pair((GRID_LAYOUT_A, GRID_LAYOUT_B))
    assert bfs_problems(a, b) == []
    assert bfs_problems(a, a) == ["a shortest route is open in both"]
    calm = parse_layout([row.replace("m", "s") for row in GRID_LAYOUT_A])
    assert "a shortest route stays small" in bfs_problems(calm, b)


def test_generator_is_deterministic_and_varied() -> None:
    assert generate_dynamic_pair(42) == generate_dynamic_pair(42)
    assert generate_dynamic_pair(np.int64(42)) == generate_dynamic_pair(42)  # type: ignore[arg-type]
    pairs = [generate_dynamic_pair(s) for s in range(100)]
    assert len({(a.rows, b.rows) for a, b in pairs}) == 100
    stats = [pair_stats(a, b) for a, b in pairs]
    starts = {a.start for a, _ in pairs}
    assert len(starts) > 30  # not one template relabelled
    assert len({s["free_a"] for s in stats}) > 10
    assert {s["start_room"] for s in stats} >= {1, 9}  # corridor starts and 3 x 3 rooms
    assert len({s["opened"] for s in stats}) > 3


def test_generator_output_is_pinned() -> None:
    # seed-K names a pre-registered layout: a change to the generator (or to NumPy's
    # Generator streams) that changes these pairs changes what recorded runs mean.
    digest = hashlib.sha256()
    for seed in range(10):
        for lay in generate_dynamic_pair(seed):
            digest.update("\n".join(lay.rows).encode() + b"\n\n")
    assert digest.hexdigest() == (
        "7c0dbc3348d12e8738c0e8c57995557a8bfdcaaab2acc98c1aae121c2f04b079"
    )
    assert generate_dynamic_pair(0)[0].rows[1] == "###sGmmmmmmm#"


def test_generator_other_shapes() -> None:
    for seed in range(20):
        a, b = generate_dynamic_pair(seed, shape=(10, 11), shortest=13)
        check_dynamic_pair(a, b, shortest=13)
        assert a.shape == (10, 11)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"seed": -1}, "seed"),
        ({"seed": "3"}, "seed"),
        ({"seed": True}, "seed"),
        ({"seed": 1.0}, "seed"),
        ({"seed": 0, "shape": (4, 13)}, "shape"),
        ({"seed": 0, "shape": "12x13"}, "shape"),
        ({"seed": 0, "shape": (12, 13, 1)}, "shape"),
        ({"seed": 0, "shortest": 5}, "shortest"),
        ({"seed": 0, "shortest": 40}, "shortest"),
        ({"seed": 0, "shortest": 19.0}, "shortest"),
        ({"seed": 0, "shape": (8, 8), "shortest": 19}, "shortest"),
    ],
)
def test_generator_bad_arguments(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        generate_dynamic_pair(**kwargs)  # type: ignore[arg-type]


def test_check_env_on_a_generated_grid() -> None:
    a, b = generate_dynamic_pair(7)
    env = VibrationGrid([a, b], switch_after=2, n_inputs=10)
    check_env(env, skip_render_check=True)
    env.reset(seed=0)
    for _ in range(2):
        env.reset()
    assert env.layout_for_trial(3) == 1 and env.layout == b


# -- names ------------------------------------------------------------------------------------
def test_pair_names() -> None:
    assert canonical_pair_name(3) == canonical_pair_name("3") == "seed-3"
    assert canonical_pair_name("seed-03") == "seed-3"
    assert canonical_pair_name("default") == "default"
    a, b = dynamic_pair("seed-5")
    assert (a, b) == generate_dynamic_pair(5)
    assert dynamic_pair("default") == _pair((GRID_LAYOUT_A, GRID_LAYOUT_B))
    for bad in ("seed-", "seed--1", -1, True, "Default", None, "٣"):
        with pytest.raises(ConfigError, match="layout"):
            canonical_pair_name(bad)


# -- the variants -----------------------------------------------------------------------------
def _opened(a: Layout, b: Layout) -> list[tuple[int, int]]:
    on_b = {c for p in shortest_paths(b) for c in p}
    return sorted(c for c in on_b if a.is_wall(c))


def _bumpable(a: Layout, cells: list[tuple[int, int]]) -> list[tuple[int, int]]:
    reach = distance_map(a)
    return [
        c
        for c in cells
        if any(
            a.in_bounds(n) and reach[n] >= 0
            for n in ((c[0] - 1, c[1]), (c[0] + 1, c[1]), (c[0], c[1] - 1), (c[0], c[1] + 1))
        )
    ]


def test_variant_never_wall_opens_solid_wall() -> None:
    a, b = _pair(GRID_VARIANT_NEVER_WALL)
    opened = _opened(a, b)
    assert opened == [(10, c) for c in range(2, 9)]
    # Only the two ends of the opened stretch touch a free cell of a; the default's one
    # opened cell has free cells of a on both sides.
    assert _bumpable(a, opened) == [(10, 2), (10, 8)]
    da, db = _pair((GRID_LAYOUT_A, GRID_LAYOUT_B))
    assert _opened(da, db) == [(10, 5)] and _bumpable(da, [(10, 5)]) == [(10, 5)]
    assert b == db  # b is the default b: the variant changes only a


def test_every_pair_has_a_bumpable_opened_cell() -> None:
    # docs/environments.md: the first wall of a on a b route follows a cell reachable in a.
    for a, b in [dynamic_pair(n) for n in NAMED_PAIRS] + [
        generate_dynamic_pair(s) for s in range(100)
    ]:
        reach = distance_map(a)
        for path in shortest_paths(b, limit=200_000):
            first = next(i for i, c in enumerate(path) if a.is_wall(c))
            assert reach[path[first - 1]] >= 0


def test_variant_corridor_start() -> None:
    a, b = _pair(GRID_VARIANT_CORRIDOR_START)
    for lay in (a, b):
        r, c = lay.start
        free = [n for n in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)) if not lay.is_wall(n)]
        assert free == [(r, c - 1), (r, c + 1)]  # one corridor cell, a corridor each side
        assert {lay.vibration_at(n) for n in free} == {"m"}
    assert [z for z, _ in vibration_runs(a, shortest_paths(a)[0])] == ["s", "m", "s"]
    assert np.argwhere(a.chars != b.chars).tolist() == [[6, 11], [10, 4]]
    assert pair_stats(a, b)["start_room"] == 1
    # a's route leaves S to the right, b's to the left.
    assert all(p[1] == (1, 7) for p in shortest_paths(a))
    assert all(p[1] == (1, 5) for p in shortest_paths(b))


# -- statistics -------------------------------------------------------------------------------
def test_pair_stats_known_answer_on_the_default_pair() -> None:
    a, b = _pair((GRID_LAYOUT_A, GRID_LAYOUT_B))
    s = pair_stats(a, b)
    assert s["free_a"] == sum(ch != "#" for row in GRID_LAYOUT_A for ch in row)
    assert s["free_b"] == s["free_a"]  # one cell closed, one opened
    assert s["large_a"] == 22
    assert (s["start_room"], s["goal_room"]) == (9, 9)
    # b's route: S, column 1 rows 2-9, row 10 columns 1-10, G; only S and G are on a's.
    assert (s["shared"], s["changes_b"]) == (2, 2)
    # a's route meets b's wall after 12 actions, at (3, 11); the best way on from there
    # in b is 31 actions (back to the top corridor's hall door, through the hall, down
    # the left and along the bottom corridor; or back to S): 12 + 31 - 19.
    assert s["detour"] == 24
    assert (s["opened"], s["opened_bumpable"], s["opened_by_route"]) == (1, 1, 0)
    assert s["bump_distance"] == 12  # S to (10, 4): 9 down, 3 right


def test_family_stats_and_command(capsys: pytest.CaptureFixture[str]) -> None:
    stats = family_stats(5, seed=3)
    per = [pair_stats(*generate_dynamic_pair(s)) for s in range(3, 8)]
    assert stats["free_a"]["min"] == min(p["free_a"] for p in per)
    assert stats["detour"]["median"] == float(np.median([p["detour"] for p in per]))
    assert stats["any_bumpable"]["mean"] == 1.0
    table = stats_markdown(stats)
    assert table.splitlines()[0].startswith("| statistic | min | median | max")
    assert main(["--stats", "2", "--seed", "0"]) == 0
    assert "| free_a |" in capsys.readouterr().out
    assert main(["--show", "variant-corridor-start"]) == 0
    assert "variant-corridor-start-a:" in capsys.readouterr().out
    assert main(["--stats", "0"]) == 2
    with pytest.raises(ConfigError, match="seed"):
        family_stats(2, seed=-1)
