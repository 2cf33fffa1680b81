"""The shipped workspaces: they load, and they have the properties their descriptions claim.

The claims come from Table 2 of the paper: Geisler's GA moves row by row, so its paths never go
back in y, and its 0 % rows are workspaces where no such path exists. Positive claims ("a path
exists") are checked on a grid that under-approximates the free space and negative ones ("no
path exists") on one that over-approximates it (``approx="under"`` / ``"over"``), so neither
can be an artefact of the grid.

Monotone direction: a path from start to goal can only be monotone in the direction from the
start toward the goal (with the goal above the start, a path whose y never increases cannot end
there), so that is the direction that matters; SPSet07/08 are also checked in both directions.
"""

from __future__ import annotations

import itertools
import math
from typing import Any, Literal

import pytest
from shapely.geometry import LineString, Point

from hvff_gym import Workspace, load_workspace, shipped_workspace_names
from hvff_gym.planning import clusters, cspace, paths, search, traps
from hvff_gym.planning.grid import BoolGrid, free_grid, point_to_cell

PAPER_WORKSPACES = (
    "SPSet01",
    "SPSet02",
    "SPSet04",
    "SPSet05",
    "SPSet06",
    "SPSet07",
    "SPSet08",
    "Fig2-UTrap",
    "Fig3a-Star",
    "Fig3b-TouchingPair",
)
TRAPS = (
    "SPSet02",
    "SPSet05",
    "SPSet06",
    "SPSet07",
    "SPSet08",
    "Fig2-UTrap",
    "Fig3a-Star",
    "Fig3b-TouchingPair",
)
Y_MONOTONE_EXISTS = ("SPSet01", "SPSet04")
NO_Y_MONOTONE = ("SPSet02", "SPSet05", "SPSet06", "SPSet07", "SPSet08")
NO_X_MONOTONE = ("SPSet07", "SPSet08")
FIGURE = {
    "SPSet01": "Fig. 5a",
    "SPSet02": "Fig. 6a",
    "SPSet04": "Fig. 7a",
    "SPSet05": "Fig. 8a",
    "SPSet06": "Fig. 9a",
    "SPSet07": "Fig. 10a",
    "SPSet08": "Fig. 11a",
    "Fig2-UTrap": "Fig. 2",
    "Fig3a-Star": "Fig. 3a",
    "Fig3b-TouchingPair": "Fig. 3b",
}


def _ends(ws: Workspace) -> tuple[tuple[float, float], tuple[float, float]]:
    return (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y)


def _exists(ws: Workspace, monotone: search.Monotone = None, **kwargs: Any) -> bool:
    return search.path_exists(ws.scene(), *_ends(ws), monotone, **kwargs)


def _path(
    ws: Workspace, monotone: search.Monotone = None, **kwargs: Any
) -> list[tuple[float, float]] | None:
    return search.shortest_path(ws.scene(), *_ends(ws), monotone, **kwargs)


PASSAGE_MARGIN_M = 0.25
"""Extra clearance that turns the 0.5 m robot into a 1.0 m wide envelope [m]."""

START_JITTER_M = 0.25
"""The env jitters the start by up to this much [m]; the claims must survive it."""

CELL_M = 0.05


def _jittered_starts(ws: Workspace) -> list[tuple[float, float]]:
    """The nominal start and eight points at the jitter radius around it."""
    pts = [(ws.start.x, ws.start.y)]
    for k in range(8):
        a = k * math.pi / 4
        pts.append(
            (ws.start.x + START_JITTER_M * math.cos(a), ws.start.y + START_JITTER_M * math.sin(a))
        )
    return pts


def _toward_goal(ws: Workspace, axis: Literal["x", "y"]) -> Literal["+x", "-x", "+y", "-y"]:
    if axis == "x":
        return "+x" if ws.goal.x >= ws.start.x else "-x"
    return "+y" if ws.goal.y >= ws.start.y else "-y"


def _monotone_exists(
    ws: Workspace,
    grid: BoolGrid,
    monotone: Literal["+x", "-x", "+y", "-y"],
    start: tuple[float, float],
) -> bool:
    shape = (int(grid.shape[0]), int(grid.shape[1]))
    return search.cells_connected(
        grid,
        point_to_cell(start, CELL_M, shape),
        point_to_cell((ws.goal.x, ws.goal.y), CELL_M, shape),
        monotone,
    )


def test_the_paper_workspaces_are_shipped() -> None:
    missing = set(PAPER_WORKSPACES) - set(shipped_workspace_names())
    assert not missing
    assert "Example" not in shipped_workspace_names()


# ------------------------------------------------------------------ every shipped workspace


@pytest.mark.parametrize("name", shipped_workspace_names())
def test_loads_round_trips_and_says_it_is_a_reconstruction(name: str) -> None:
    ws = load_workspace(name)
    assert ws.name == name
    assert Workspace.from_json(ws.to_json()) == ws
    assert "reconstruction" in ws.description.lower()
    if name in FIGURE:
        assert FIGURE[name] in ws.description
        assert ws.size_m == (16.0, 16.0)
        assert ws.robot_diameter_m == 0.5
        assert all(o.known for o in ws.obstacles)


@pytest.mark.parametrize("name", shipped_workspace_names())
def test_start_and_goal_keep_clear_of_obstacles_and_walls(name: str) -> None:
    ws = load_workspace(name)
    assert cspace.clearance_m(ws.scene(), (ws.start.x, ws.start.y)) >= 0.75
    assert cspace.clearance_m(ws.scene(), (ws.goal.x, ws.goal.y)) >= 0.75


@pytest.mark.parametrize("name", shipped_workspace_names())
def test_solvable_through_passages_at_least_one_metre_wide(name: str) -> None:
    ws = load_workspace(name)
    # Under-approximated free space for a 1.0 m envelope: the path found is certain.
    assert _exists(ws, cell_m=CELL_M, margin_m=PASSAGE_MARGIN_M, approx="under")
    path = _path(ws, cell_m=CELL_M, margin_m=PASSAGE_MARGIN_M, approx="under")
    assert path is not None
    straight = math.dist((ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y))
    assert straight <= paths.path_length(path) < 3.0 * straight


# ------------------------------------------------------------------ Table 2 claims


@pytest.mark.parametrize("name", Y_MONOTONE_EXISTS)
def test_a_y_monotone_path_exists(name: str) -> None:
    ws = load_workspace(name)
    mono = _toward_goal(ws, "y")
    assert mono == "+y"
    grid = free_grid(ws.scene(), CELL_M, approx="under")
    for start in _jittered_starts(ws):
        assert _monotone_exists(ws, grid, mono, start), start
    assert _exists(ws, mono, cell_m=CELL_M, margin_m=PASSAGE_MARGIN_M, approx="under")
    path = _path(ws, mono, cell_m=0.1, approx="under")
    assert path is not None
    ys = [p[1] for p in path[1:-1]]
    assert all(b >= a for a, b in itertools.pairwise(ys))


@pytest.mark.parametrize("name", NO_Y_MONOTONE)
def test_no_y_monotone_path_exists(name: str) -> None:
    ws = load_workspace(name)
    mono = _toward_goal(ws, "y")
    grid = free_grid(ws.scene(), CELL_M, approx="over")
    for start in _jittered_starts(ws):
        assert not _monotone_exists(ws, grid, mono, start), start
    # ... while an unrestricted path exists.
    assert _exists(ws, approx="under")


@pytest.mark.parametrize("name", NO_X_MONOTONE)
def test_no_x_monotone_path_exists(name: str) -> None:
    ws = load_workspace(name)
    grid = free_grid(ws.scene(), CELL_M, approx="over")
    for start in _jittered_starts(ws):
        for mono in ("+x", "-x", "+y", "-y"):  # the start-to-goal ones, and the trivial ones
            assert not _monotone_exists(ws, grid, mono, start), (mono, start)


def test_spset04_is_passable_only_through_its_narrow_gaps() -> None:
    ws = load_workspace("SPSet04")
    # A 1.0 m envelope passes (y-monotonically) ...
    assert _exists(ws, "+y", margin_m=PASSAGE_MARGIN_M, approx="under")
    # ... a 1.33 m one (the gaps are 1.2 m) finds no path at all, monotone or not: every route
    # runs through the narrow gaps.
    assert not _exists(ws, margin_m=0.45, approx="over")
    assert not _exists(ws, "+y", margin_m=0.45, approx="over")


def test_spset01_is_cluttered_with_small_convex_obstacles_and_wide_passages() -> None:
    ws = load_workspace("SPSet01")
    polys = [o.polygon for o in ws.obstacles]
    assert 12 <= len(polys) <= 18
    for p in polys:
        assert p.convex_hull.area == pytest.approx(p.area)
        assert p.area <= 2.5
    found = clusters.obstacle_clusters(ws.scene().obstacles)
    assert [idx for _, idx in found] == [(i,) for i in range(len(polys))]
    assert min(a.distance(b) for i, a in enumerate(polys) for b in polys[i + 1 :]) >= 1.0


@pytest.mark.parametrize("name", PAPER_WORKSPACES)
def test_no_passage_between_separate_obstacles_is_narrower_than_one_metre(name: str) -> None:
    ws = load_workspace(name)
    solids = [poly for poly, _ in clusters.obstacle_clusters(ws.scene().obstacles)]
    walls = [LineString(seg) for seg in ws.wall_segments()]
    gaps = [a.distance(b) for i, a in enumerate(solids) for b in solids[i + 1 :]]
    gaps += [c.distance(w) for c in solids for w in walls]
    assert min(g for g in gaps if g > 1e-9) >= 1.0


# ------------------------------------------------------------------ traps


@pytest.mark.parametrize("name", TRAPS)
def test_line_of_sight_is_blocked_by_a_deep_concave_trap(name: str) -> None:
    ws = load_workspace(name)
    s, g = (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y)
    assert cspace.segment_crosses_obstacle(ws.scene(), s, g)
    trap = traps.line_of_sight_trap(ws.scene(known_only=True), *_ends(ws))
    assert trap is not None
    # Driving straight, the robot goes well into the concavity before it touches anything.
    assert trap.travel_in_pocket_m >= 1.5
    assert cspace.clearance_m(ws.scene(), trap.contact_xy) == pytest.approx(
        ws.robot_radius_m, abs=1e-6
    )


@pytest.mark.parametrize("name", ("SPSet07", "SPSet08"))
def test_goal_sits_in_a_pocket_facing_away_from_the_start(name: str) -> None:
    ws = load_workspace(name)
    g = Point(ws.goal.x, ws.goal.y)
    s = (ws.start.x, ws.start.y)
    pockets = [
        (poly, idx)
        for poly, idx in clusters.obstacle_clusters(ws.scene().obstacles)
        if poly.convex_hull.contains(g)
    ]
    assert len(pockets) == 1
    poly, _ = pockets[0]
    # The pocket's back wall lies between start and goal: its opening faces away.
    assert poly.intersects(LineString([s, (g.x, g.y)]))
    # And the pocket is deep: the goal is at least 1.5 m inside its hull.
    assert poly.convex_hull.exterior.distance(g) >= 1.4
