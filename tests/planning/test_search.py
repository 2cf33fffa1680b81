"""hvff_gym.planning (cspace, clusters, traps, grid, search, paths) on tiny hand-made scenes
whose answers are known."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
from shapely.geometry import Point, Polygon, box

from hvff_gym.planning import clusters, cspace, grid, paths, search, traps
from hvff_gym.planning.scene import Point2, Scene


@dataclass(frozen=True)
class Case:
    """A scene with a start and a goal."""

    scene: Scene
    start: Point2
    goal: Point2


def _ws(
    size: tuple[float, float],
    start: tuple[float, float],
    goal: tuple[float, float],
    obstacles: list[list[list[float]]],
    diameter: float = 0.5,
) -> Case:
    polys = tuple(Polygon([tuple(v) for v in o]) for o in obstacles)
    return Case(Scene(size, polys, 0.5 * diameter, "<test>"), start, goal)


def _exists(
    case: Case, monotone: search.Monotone = None, goal: Point2 | None = None, **kwargs: Any
) -> bool:
    return search.path_exists(case.scene, case.start, goal or case.goal, monotone, **kwargs)


def _path(
    case: Case, monotone: search.Monotone = None, goal: Point2 | None = None, **kwargs: Any
) -> list[Point2] | None:
    return search.shortest_path(case.scene, case.start, goal or case.goal, monotone, **kwargs)


def _rect(x0: float, y0: float, x1: float, y1: float) -> list[list[float]]:
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


EMPTY = _ws((8.0, 8.0), (1.05, 1.05), (5.05, 5.05), [])

# A vertical wall standing on the floor: the robot must climb over its top (y up to 6.25) and
# come back down, so a path exists whose x never decreases but none whose y never decreases.
WALL = _ws((8.0, 8.0), (2.0, 1.0), (6.0, 1.0), [_rect(3.9, 0.0, 4.1, 6.0)])

# A 1.0 m gap in a wall across the field: a 0.5 m robot passes, a 1.1 m one does not.
GAP = _ws(
    (6.0, 6.0), (3.0, 1.0), (3.0, 5.0), [_rect(0.0, 2.9, 2.5, 3.1), _rect(3.5, 2.9, 6.0, 3.1)]
)

# A cup opening downward over the start; its arms end 1.2 m above the floor, below the start.
CUP = [
    [1.0, 1.2],
    [1.2, 1.2],
    [1.2, 4.8],
    [4.8, 4.8],
    [4.8, 1.2],
    [5.0, 1.2],
    [5.0, 5.0],
    [1.0, 5.0],
]
CUPPED = _ws((8.0, 8.0), (3.0, 3.0), (3.0, 7.0), [CUP])
# The same cup with its arms reaching down only to y = 3.5: the start is below the mouth.
SHORT_CUP = [
    [1.0, 3.5],
    [1.2, 3.5],
    [1.2, 4.8],
    [4.8, 4.8],
    [4.8, 3.5],
    [5.0, 3.5],
    [5.0, 5.0],
    [1.0, 5.0],
]
UNDER_CUP = _ws((8.0, 8.0), (3.0, 1.5), (3.0, 7.0), [SHORT_CUP])


# ------------------------------------------------------------------ shapely helpers


def test_inflated_obstacles_grow_obstacles_and_walls_by_the_radius() -> None:
    ws = _ws((4.0, 4.0), (1.0, 1.0), (3.5, 3.5), [_rect(2.0, 2.0, 3.0, 3.0)])
    region = cspace.inflated_obstacles(ws.scene)
    assert region.contains(Point(3.2, 2.5))  # 0.20 m from the square
    assert not region.contains(Point(3.3, 2.5))  # 0.30 m
    assert region.contains(Point(0.2, 1.0))  # 0.20 m from the left wall
    assert not region.contains(Point(0.3, 1.0))
    assert region.contains(Point(-0.5, 1.0))  # outside the field
    # Blocked area in the field: the wall band 16 - (4 - 2r)^2 = 3.75 plus the square grown by
    # r with rounded corners, (1 + 2r)^2 - (4 - pi) r^2 = 2.1963.
    r = 0.25
    blocked = region.intersection(box(0.0, 0.0, 4.0, 4.0)).area
    assert blocked == pytest.approx(3.75 + (1.0 + 2 * r) ** 2 - (4 - math.pi) * r * r, abs=1e-3)
    # A margin grows it further; a negative one below -radius is refused.
    assert cspace.inflated_obstacles(ws.scene, margin_m=0.1).contains(Point(3.3, 2.5))
    with pytest.raises(ValueError, match="margin_m"):
        cspace.inflated_obstacles(ws.scene, margin_m=-0.3)


def test_clearance_and_segment_crossing() -> None:
    ws = _ws((4.0, 4.0), (0.75, 0.75), (3.5, 3.5), [_rect(2.0, 2.0, 3.0, 3.0)])
    assert cspace.clearance_m(ws.scene, (1.0, 2.5)) == pytest.approx(1.0)
    assert cspace.clearance_m(ws.scene, (3.5, 3.6)) == pytest.approx(0.4)  # top wall
    assert cspace.clearance_m(ws.scene, (2.5, 2.5)) == 0.0
    assert cspace.segment_crosses_obstacle(ws.scene, (0.5, 0.5), (3.5, 3.5))
    # Passes 0.5 m above.
    assert not cspace.segment_crosses_obstacle(ws.scene, (0.5, 3.5), (3.5, 3.5))
    assert cspace.segment_crosses_obstacle(ws.scene, (0.5, 3.5), (3.5, 3.5), inflate_m=0.6)
    assert cspace.segment_crosses_obstacle(ws.scene, (0.5, 3.0), (3.5, 3.0))  # grazing the top edge


def test_obstacle_clusters_join_touching_obstacles_only() -> None:
    ws = _ws(
        (8.0, 8.0),
        (1.0, 1.0),
        (7.0, 7.0),
        [_rect(2.0, 2.0, 3.0, 3.0), _rect(3.0, 2.0, 4.0, 3.0), _rect(5.0, 5.0, 6.0, 6.0)],
    )
    found = clusters.obstacle_clusters(ws.scene.obstacles)
    assert [idx for _, idx in found] == [(0, 1), (2,)]
    assert found[0][0].area == pytest.approx(2.0)


def test_line_of_sight_trap_in_a_u_and_none_at_a_convex_face() -> None:
    # U opening down: inner x in [3, 5], mouth at y = 4, inner base at y = 6.
    u = [
        [2.8, 4.0],
        [3.0, 4.0],
        [3.0, 6.0],
        [5.0, 6.0],
        [5.0, 4.0],
        [5.2, 4.0],
        [5.2, 6.2],
        [2.8, 6.2],
    ]
    ws = _ws((8.0, 10.0), (4.0, 1.0), (4.0, 9.0), [u])
    trap = traps.line_of_sight_trap(ws.scene, ws.start, ws.goal)
    assert trap is not None
    assert trap.contact_xy == pytest.approx((4.0, 5.75))
    assert trap.travel_in_pocket_m == pytest.approx(1.75)  # from the mouth (y 4) to y 5.75
    assert trap.obstacle_indices == (0,)
    block = _ws((8.0, 10.0), (4.0, 1.0), (4.0, 9.0), [_rect(3.0, 4.0, 5.0, 6.2)])
    assert traps.line_of_sight_trap(block.scene, block.start, block.goal) is None
    assert traps.line_of_sight_trap(EMPTY.scene, EMPTY.start, EMPTY.goal) is None


# ------------------------------------------------------------------ the grid


def test_grid_indexing_is_row_y_col_x() -> None:
    shape = grid.grid_shape(EMPTY.scene, 0.1)
    assert shape == (80, 80)
    assert grid.point_to_cell((0.35, 1.25), 0.1, shape) == (12, 3)
    assert grid.cell_centre(12, 3, 0.1) == pytest.approx((0.35, 1.25))
    assert grid.point_to_cell((8.0, -1.0), 0.1, shape) == (0, 79)  # clipped
    ws = _ws((8.0, 4.0), (1.0, 1.0), (7.0, 3.0), [_rect(6.0, 0.0, 8.0, 1.0)])
    free = grid.free_grid(ws.scene, 0.1)
    assert free.shape == (40, 80)
    assert not free[grid.point_to_cell((7.0, 0.5), 0.1, free.shape)]  # inside the block
    assert free[grid.point_to_cell((7.0, 2.0), 0.1, free.shape)]
    assert free[5, 10] and not free[5, 75]  # (x 1.05, y 0.55) free, (x 7.55, y 0.55) not


def test_free_grid_area_and_approximation_order() -> None:
    cell = 0.05
    counts = {
        a: int(grid.free_grid(EMPTY.scene, cell, approx=a).sum())
        for a in ("under", "centre", "over")
    }
    # An empty 8 x 8 field leaves the centre the square (r, 8 - r)^2, r = 0.25; cell centres are
    # at 0.025 + 0.05 k. "centre": 0.275 .. 7.725, 150 per axis. "under" shrinks the square by
    # h = 0.0354 per side: 0.325 .. 7.675, 148. "over" grows it: 0.225 .. 7.775, 152.
    assert counts == {"under": 148**2, "centre": 150**2, "over": 152**2}
    with pytest.raises(ValueError, match="approx"):
        grid.free_grid(EMPTY.scene, cell, approx="inner")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="cell_m"):
        grid.free_grid(EMPTY.scene, 0.0)
    # Any cell size works (the GA plans on 1 m cells); only the cell count is capped.
    assert grid.free_grid(EMPTY.scene, 1.0).shape == (8, 8)
    with pytest.raises(ValueError, match="MAX_GRID_CELLS"):
        grid.free_grid(EMPTY.scene, 1e-3)


def test_shortest_path_lengths_in_an_empty_field() -> None:
    diag = _path(EMPTY, cell_m=0.1)
    assert diag is not None
    assert paths.path_length(diag) == pytest.approx(4.0 * math.sqrt(2.0), abs=1e-9)
    assert diag[0] == (1.05, 1.05) and diag[-1] == (5.05, 5.05)
    straight = _path(EMPTY, cell_m=0.1, goal=(5.05, 1.05))
    assert straight is not None
    assert paths.path_length(straight) == pytest.approx(4.0, abs=1e-9)
    assert len(straight) == 2 + 41


def test_a_gap_passes_the_robot_but_not_a_wider_one() -> None:
    assert _exists(GAP, approx="under")
    assert _exists(GAP, "+y", approx="under")
    # margin 0.3: a 1.1 m robot in a 1.0 m gap, even on the optimistic grid.
    assert not _exists(GAP, margin_m=0.3, approx="over")
    assert _path(GAP, margin_m=0.3, approx="over") is None
    path = _path(GAP, cell_m=0.05)
    assert path is not None
    assert paths.path_length(path) == pytest.approx(4.0, abs=0.08)  # straight up the gap
    assert all(abs(p[0] - 3.0) < 0.05 for p in path)


def test_wall_path_goes_over_the_top_and_is_x_but_not_y_monotone() -> None:
    # The centre must cross x = 4 at y >= 6.25 (wall top plus radius): by the triangle
    # inequality the path is at least 2 * hypot(2, 5.25) = 11.24 m long.
    lower_bound = 2.0 * math.hypot(2.0, 5.25)
    path = _path(WALL, cell_m=0.05, approx="under")
    assert path is not None
    length = paths.path_length(path)
    assert lower_bound < length < 1.15 * lower_bound  # the 8-connected metric: up to +8 %
    assert max(p[1] for p in path) > 6.25 - 1e-9  # it climbs over the wall's top
    smooth = paths.smooth_path(WALL.scene, path)
    assert lower_bound < paths.path_length(smooth) < min(length, 1.05 * lower_bound)
    assert len(smooth) < len(path) // 10
    assert _exists(WALL, "+x", approx="under")
    assert not _exists(WALL, "+y", approx="over")
    assert not _exists(WALL, "-x", approx="over")
    mono = _path(WALL, "+x", cell_m=0.05, approx="under")
    assert mono is not None
    xs = [p[0] for p in mono[1:-1]]
    assert all(b >= a for a, b in itertools.pairwise(xs))
    assert _path(WALL, "+y", cell_m=0.05) is None


def test_monotone_path_exists_below_a_cup_but_not_inside_it() -> None:
    # Inside the cup the robot must first go down below the arms' ends (y 1.2 - 0.25).
    assert _exists(CUPPED, approx="under")
    assert not _exists(CUPPED, "+y", approx="over")
    path = _path(CUPPED, cell_m=0.05, approx="under")
    assert path is not None
    assert min(p[1] for p in path) < 0.95
    # Below a shorter cup, a path whose y never decreases goes around the cup's side.
    assert _exists(UNDER_CUP, "+y", approx="under")
    mono = _path(UNDER_CUP, "+y", cell_m=0.05, approx="under")
    assert mono is not None
    ys = [p[1] for p in mono[1:-1]]
    assert all(b >= a for a, b in itertools.pairwise(ys))
    # It must reach x <= 0.75 (left of the arm, r away) on the way: reflecting the goal in
    # x = 0.75 bounds its length below by hypot(3 - 0.75 + 3 - 0.75, 7 - 1.5) = 7.11 m.
    assert 7.11 < paths.path_length(mono) < 1.15 * 7.11


@pytest.mark.parametrize("monotone", [None, "+x", "-x", "+y", "-y"])
@pytest.mark.parametrize("ws", [WALL, CUPPED, UNDER_CUP, GAP], ids=["wall", "cup", "under", "gap"])
def test_connectivity_and_shortest_path_agree(ws: Case, monotone: search.Monotone) -> None:
    exists = _exists(ws, monotone, cell_m=0.1)
    path = _path(ws, monotone, cell_m=0.1)
    assert exists == (path is not None)


def test_cells_connected_on_a_hand_grid() -> None:
    cells = np.array(
        [
            [1, 1, 1, 1],  # row 0 (bottom)
            [1, 0, 0, 0],
            [1, 0, 1, 1],  # the start (2, 2) sits on a shelf over blocked cells
            [1, 1, 1, 0],
        ],
        dtype=bool,
    )
    # Down to (0, 3): only by climbing to row 3 first and going round by column 0.
    assert search.cells_connected(cells, (2, 2), (0, 3))
    assert not search.cells_connected(cells, (2, 2), (0, 3), "-y")
    assert not search.cells_connected(cells, (2, 2), (0, 3), "+y")  # the goal is lower: trivial
    assert not search.cells_connected(cells, (2, 2), (0, 3), "+x")  # column 0 is on the way
    # Up to (3, 0): (2, 2) -> (3, 1) -> (3, 0) never decreases the row, never increases the col.
    assert search.cells_connected(cells, (2, 2), (3, 0), "+y")
    assert search.cells_connected(cells, (2, 2), (3, 0), "-x")
    assert not search.cells_connected(cells, (2, 2), (3, 0), "+x")
    assert not search.cells_connected(cells, (2, 2), (3, 0), "-y")
    with pytest.raises(ValueError, match="blocked"):
        search.cells_connected(cells, (1, 1), (3, 0))
    with pytest.raises(ValueError, match="monotone"):
        search.cells_connected(cells, (2, 2), (3, 0), "up")  # type: ignore[arg-type]


def test_a_blocked_start_is_reported() -> None:
    with pytest.raises(ValueError, match="start"):
        _exists(GAP, margin_m=1.0)
