"""Shapely/numpy geometry on a workspace: C-space inflation, an occupancy grid, grid paths,
line-of-sight tests and concave traps.

Two views of the free space live here:

* exact shapely geometry: :func:`inflated_obstacles` is the C-space obstacle region (every
  obstacle and wall grown by the robot radius), used for segment and clearance tests;
* an occupancy grid of the robot *centre*, :func:`free_grid`, searched 8-connected by
  :func:`grid_path_exists` and :func:`grid_shortest_path`, optionally restricted to paths that
  are monotone in x or y (the Table 2 question: Geisler's GA moves row by row, so it can only
  find paths whose y never decreases).

A grid is approximate. The ``approx`` argument says in which direction, so that a conclusion
can be made certain: ``"under"`` under-approximates the free space (a path found is truly
collision-free, so "a path exists" is certain), ``"over"`` over-approximates it (so "no path
exists" is certain), ``"centre"`` samples cell centres only (neither is certain, errors are
bounded by half a cell diagonal of clearance).

Indexing: ``grid[row, col]`` with ``row`` the y index and ``col`` the x index; the cell
``(row, col)`` is the square ``[col*c, (col+1)*c] x [row*c, (row+1)*c]`` for cell size ``c``,
so row 0 is at the bottom (y up, as in the workspace frame, not as in an image).
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import LineString, Point, Polygon, box
from shapely.geometry.base import BaseGeometry
from shapely.ops import unary_union

from hvff_gym.workspace import Workspace

Monotone = Literal[None, "+x", "-x", "+y", "-y"]
"""A monotonicity restriction on grid paths: ``"+y"`` means y never decreases along the path,
``"-x"`` means x never increases, ``None`` means unrestricted."""

Approx = Literal["centre", "under", "over"]
"""How a grid cell is judged free: by its centre, so that the free space is under-approximated
(the whole cell is free), or so that it is over-approximated (some point of the cell may be
free). See the module docstring."""

Point2 = tuple[float, float]
"""A point ``(x, y)`` [m]."""

BoolGrid = npt.NDArray[np.bool_]
"""A boolean occupancy grid indexed ``[row (y), col (x)]``."""

DEFAULT_CELL_M = 0.05
"""Default grid cell size [m]: a tenth of the robot diameter, fine enough that a 1 m passage
is 20 cells wide."""

_MONOTONE_VALUES: tuple[Monotone, ...] = (None, "+x", "-x", "+y", "-y")
_APPROX_VALUES: tuple[Approx, ...] = ("centre", "under", "over")
_SQRT2 = math.sqrt(2.0)


# ------------------------------------------------------------------------------ shapely


def _obstacle_polygons(workspace: Workspace, known_only: bool) -> list[Polygon]:
    obstacles = workspace.known_obstacles if known_only else workspace.obstacles
    return [o.polygon for o in obstacles]


def inflated_obstacles(workspace: Workspace, margin_m: float = 0.0,
                       known_only: bool = False) -> BaseGeometry:
    """The C-space obstacle region for the robot centre.

    The union of every obstacle buffered by ``robot_radius_m + margin_m`` and of the band within
    that distance of the four walls (extended one metre outside the field, so the region also
    covers everything outside it). A robot centre strictly outside the region keeps a clearance
    greater than ``margin_m`` to every obstacle and wall.

    Args:
        workspace: The workspace.
        margin_m: Extra clearance beyond the robot radius [m]; may be negative down to minus
            the robot radius (a smaller robot).
        known_only: Use only the obstacles on the a-priori map (what a policy may read).

    Raises:
        ValueError: if ``robot_radius_m + margin_m`` is negative.
    """
    grow = workspace.robot_radius_m + margin_m
    if grow < 0.0:
        raise ValueError(f"margin_m={margin_m!r} shrinks the robot below zero radius "
                         f"(robot radius {workspace.robot_radius_m:g} m); use margin_m >= "
                         f"{-workspace.robot_radius_m:g}")
    w, h = workspace.size_m
    outer = box(-grow - 1.0, -grow - 1.0, w + grow + 1.0, h + grow + 1.0)
    parts: list[BaseGeometry] = []
    if 2.0 * grow < min(w, h):
        parts.append(outer.difference(box(grow, grow, w - grow, h - grow)))
    else:
        parts.append(outer)
    parts.extend(p.buffer(grow) if grow > 0.0 else p for p in
                 _obstacle_polygons(workspace, known_only))
    return unary_union(parts)


def clearance_m(workspace: Workspace, point: Point2, known_only: bool = False) -> float:
    """Distance from ``point`` to the nearest obstacle or wall [m] (0 inside an obstacle)."""
    x, y = point
    w, h = workspace.size_m
    best = min(x, y, w - x, h - y)
    p = Point(x, y)
    for poly in _obstacle_polygons(workspace, known_only):
        best = min(best, poly.distance(p))
    return max(best, 0.0)


def segment_crosses_obstacle(workspace: Workspace, p0: Point2, p1: Point2,
                             inflate_m: float = 0.0, known_only: bool = False) -> bool:
    """Whether the straight segment ``p0 -> p1`` meets an obstacle (touching counts).

    Args:
        workspace: The workspace.
        p0: Segment start ``(x, y)`` [m].
        p1: Segment end ``(x, y)`` [m].
        inflate_m: Grow the obstacles by this much first [m]; ``0`` tests the bare polygons
            (the paper's line of sight), ``workspace.robot_radius_m`` tests whether the robot
            could drive the segment. Walls are not included.
        known_only: Use only the obstacles on the a-priori map.
    """
    seg = LineString([p0, p1]) if p0 != p1 else Point(p0)
    return any((poly.buffer(inflate_m) if inflate_m > 0.0 else poly).intersects(seg)
               for poly in _obstacle_polygons(workspace, known_only))


def obstacle_clusters(workspace: Workspace,
                      known_only: bool = False) -> list[tuple[Polygon, tuple[int, ...]]]:
    """Groups of touching or overlapping obstacles, each as ``(union polygon, indices)``.

    Indices refer to ``workspace.obstacles``; clusters are sorted by their smallest index. Two
    bars that touch (the V of Fig. 3b) form one cluster. If members touch in single points only,
    their union is not one polygon; it is then taken after growing each member by 1 um.
    """
    indexed = [(i, o.polygon) for i, o in enumerate(workspace.obstacles)
               if o.known or not known_only]
    # Union-find over "intersects" (touching counts).
    parent = {i: i for i, _ in indexed}

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a in range(len(indexed)):
        for b in range(a + 1, len(indexed)):
            ia, pa = indexed[a]
            ib, pb = indexed[b]
            if pa.intersects(pb):
                parent[find(ia)] = find(ib)
    groups: dict[int, list[int]] = {}
    for i, _ in indexed:
        groups.setdefault(find(i), []).append(i)
    polys = dict(indexed)
    out: list[tuple[Polygon, tuple[int, ...]]] = []
    for members in sorted(groups.values(), key=min):
        union = unary_union([polys[i] for i in members])
        if union.geom_type != "Polygon":  # touching in one point only: keep it whole via hull
            union = unary_union([polys[i].buffer(1e-6) for i in members])
        out.append((union, tuple(sorted(members))))
    return out


@dataclass(frozen=True)
class LineOfSightTrap:
    """A concave trap on the line of sight, as the robot would meet it driving straight.

    Attributes:
        contact_xy: Where the robot centre is when the robot, driving the straight start-goal
            segment, first touches an obstacle [m].
        travel_in_pocket_m: Length of that straight drive inside the convex hull of the touched
            cluster of obstacles [m]: how deep into the concavity the robot has gone when it is
            stopped (0 would mean a convex face).
        obstacle_indices: Indices (into ``workspace.obstacles``) of the touched cluster.
    """

    contact_xy: Point2
    travel_in_pocket_m: float
    obstacle_indices: tuple[int, ...]


def line_of_sight_trap(workspace: Workspace, known_only: bool = False) -> LineOfSightTrap | None:
    """The concave trap a robot driving straight from start to goal runs into, if any.

    This is the paper's index ``I_LS = 1`` (Section 4.1.2.1) made objective: the robot (a disc)
    drives the start-goal segment until it touches an obstacle; it is trapped if at that moment
    its centre is inside the convex hull of the touched cluster of obstacles, i.e. in a
    concavity that an attractive-repulsive potential cannot slide out of sideways. Field walls
    are not part of a cluster, so pockets closed only by a wall are not seen (the test errs
    toward "no trap").

    Returns:
        ``None`` if the straight drive is collision-free or ends against a convex face.
    """
    start = (workspace.start.x, workspace.start.y)
    goal = (workspace.goal.x, workspace.goal.y)
    line = LineString([start, goal])
    r = workspace.robot_radius_m
    clusters = obstacle_clusters(workspace, known_only)
    best_s = math.inf
    best_k = -1
    for k, (poly, _) in enumerate(clusters):
        hit = line.intersection(poly.buffer(r))
        if hit.is_empty:
            continue
        s = min(line.project(Point(c)) for g in getattr(hit, "geoms", [hit]) for c in g.coords)
        if s < best_s:
            best_s, best_k = s, k
    if best_k < 0:
        return None
    contact = line.interpolate(best_s)
    poly, members = clusters[best_k]
    hull = poly.convex_hull
    if not hull.contains(contact):
        return None
    approach = LineString([start, (contact.x, contact.y)])
    return LineOfSightTrap(contact_xy=(contact.x, contact.y),
                           travel_in_pocket_m=approach.intersection(hull).length,
                           obstacle_indices=members)


# ------------------------------------------------------------------------------ the grid


def _check_cell(cell_m: float) -> None:
    if not (isinstance(cell_m, (int, float)) and 0.0 < cell_m <= 0.25):
        raise ValueError(f"cell_m must be in (0, 0.25] m, got {cell_m!r}; use e.g. 0.05")


def grid_shape(workspace: Workspace, cell_m: float = DEFAULT_CELL_M) -> tuple[int, int]:
    """``(rows, cols)`` of the grid covering the field (the last row/col may stick out)."""
    _check_cell(cell_m)
    w, h = workspace.size_m
    return (math.ceil(h / cell_m - 1e-9), math.ceil(w / cell_m - 1e-9))


def point_to_cell(point: Point2, cell_m: float, shape: tuple[int, int]) -> tuple[int, int]:
    """The ``(row, col)`` of the cell containing ``point``, clipped into a grid of ``shape``.

    ``row = floor(y / cell_m)`` (the y index), ``col = floor(x / cell_m)`` (the x index).
    """
    row = min(max(math.floor(point[1] / cell_m), 0), shape[0] - 1)
    col = min(max(math.floor(point[0] / cell_m), 0), shape[1] - 1)
    return (row, col)


def cell_centre(row: int, col: int, cell_m: float) -> Point2:
    """The centre ``(x, y)`` [m] of the cell ``(row, col)``."""
    return ((col + 0.5) * cell_m, (row + 0.5) * cell_m)


def free_grid(workspace: Workspace, cell_m: float = DEFAULT_CELL_M, margin_m: float = 0.0,
              known_only: bool = False, approx: Approx = "centre") -> BoolGrid:
    """Occupancy grid of the robot centre: ``True`` where the robot may be.

    Indexed ``grid[row, col]``, row = y index from the bottom, col = x index (see
    :func:`point_to_cell`, :func:`cell_centre`). Shape :func:`grid_shape`.

    Approximation (``approx``), with ``c`` the cell size and ``h = c / sqrt(2)`` half its
    diagonal, and "clearance" the distance to the nearest obstacle or wall:

    * ``"centre"``: free iff the cell centre has clearance > radius + margin.
    * ``"under"`` (conservative): free iff the centre has clearance > radius + margin + h, so
      every point of the cell is collision-free. Any 8-connected path through free cells, drawn
      between cell centres, is collision-free with the given margin.
    * ``"over"`` (optimistic): free iff the centre has clearance > radius + margin - h, so every
      cell that contains any collision-free point is free. If no grid path exists, no
      continuous path exists either (a continuous path visits an 8-connected chain of cells,
      monotone if the path is).

    Args:
        workspace: The workspace.
        cell_m: Cell size [m], in ``(0, 0.25]``.
        margin_m: Extra clearance beyond the robot radius [m] (may be negative).
        known_only: Use only the obstacles on the a-priori map.
        approx: ``"centre"``, ``"under"`` or ``"over"``, as above.
    """
    _check_cell(cell_m)
    if approx not in _APPROX_VALUES:
        raise ValueError(f"approx must be one of {_APPROX_VALUES}, got {approx!r}")
    half_diag = cell_m / _SQRT2
    grow = margin_m + {"centre": 0.0, "under": half_diag, "over": -half_diag}[approx]
    region = inflated_obstacles(workspace, grow, known_only)
    shapely.prepare(region)
    rows, cols = grid_shape(workspace, cell_m)
    xs = (np.arange(cols) + 0.5) * cell_m
    ys = (np.arange(rows) + 0.5) * cell_m
    gx, gy = np.meshgrid(xs, ys)
    blocked = shapely.intersects_xy(region, gx, gy)
    return np.asarray(~blocked, dtype=bool)


# ------------------------------------------------------------------------------ searches


def _moves(monotone: Monotone) -> list[tuple[int, int]]:
    """8-connected ``(d_row, d_col)`` moves allowed under ``monotone``."""
    out = []
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if (dr, dc) == (0, 0):
                continue
            if (monotone == "+y" and dr < 0) or (monotone == "-y" and dr > 0):
                continue
            if (monotone == "+x" and dc < 0) or (monotone == "-x" and dc > 0):
                continue
            out.append((dr, dc))
    return out


def _endpoints(workspace: Workspace, grid: BoolGrid, cell_m: float, start: Point2 | None,
               goal: Point2 | None) -> tuple[Point2, Point2, tuple[int, int], tuple[int, int]]:
    p0 = start if start is not None else (workspace.start.x, workspace.start.y)
    p1 = goal if goal is not None else (workspace.goal.x, workspace.goal.y)
    shape = (int(grid.shape[0]), int(grid.shape[1]))
    c0 = point_to_cell(p0, cell_m, shape)
    c1 = point_to_cell(p1, cell_m, shape)
    for label, p, c in (("start", p0, c0), ("goal", p1, c1)):
        if not grid[c]:
            raise ValueError(f"{workspace.source}: {label} {p} lies in a blocked grid cell {c} "
                             f"at this margin/approximation; use a smaller margin_m or cell_m")
    return p0, p1, c0, c1


def _check_monotone(monotone: Monotone) -> None:
    if monotone not in _MONOTONE_VALUES:
        raise ValueError(f"monotone must be one of {_MONOTONE_VALUES}, got {monotone!r}")


def _runs_reached(free_row: BoolGrid, seed: BoolGrid) -> BoolGrid:
    """Cells of ``free_row`` in a horizontal run of free cells that contains a seed cell."""
    starts = free_row & ~np.concatenate(([False], free_row[:-1]))
    run_id = np.cumsum(starts) * free_row  # 0 for blocked cells, 1.. for runs
    hit = np.zeros(int(run_id.max()) + 1, dtype=bool)
    hit[run_id[seed & free_row]] = True
    hit[0] = False
    return np.asarray(hit[run_id], dtype=bool)


def _monotone_sweep(grid: BoolGrid, c0: tuple[int, int], c1: tuple[int, int]) -> bool:
    """Row sweep for "+y": is ``c1`` reachable from ``c0`` with rows never decreasing?"""
    r0, col0 = c0
    r1, col1 = c1
    if r1 < r0:
        return False
    seed = np.zeros(grid.shape[1], dtype=bool)
    seed[col0] = True
    reach = _runs_reached(grid[r0], seed)
    for r in range(r0 + 1, r1 + 1):
        if not reach.any():
            return False
        spread = reach.copy()
        spread[1:] |= reach[:-1]
        spread[:-1] |= reach[1:]
        reach = _runs_reached(grid[r], spread)
    return bool(reach[col1])


def _to_plus_y(grid: BoolGrid, cells: Sequence[tuple[int, int]],
               monotone: Literal["+x", "-x", "+y", "-y"]
               ) -> tuple[BoolGrid, list[tuple[int, int]]]:
    """Re-index the grid so that ``monotone`` becomes "+y" (rows never decrease)."""
    rows = grid.shape[0]
    if monotone == "+y":
        return grid, list(cells)
    if monotone == "-y":
        return grid[::-1], [(rows - 1 - r, c) for r, c in cells]
    t = grid.T
    if monotone == "+x":
        return t, [(c, r) for r, c in cells]
    return t[::-1], [(t.shape[0] - 1 - c, r) for r, c in cells]


def cells_connected(grid: BoolGrid, start_cell: tuple[int, int], goal_cell: tuple[int, int],
                    monotone: Monotone = None) -> bool:
    """Whether an 8-connected path of free cells joins two cells of ``grid``.

    ``grid`` is indexed ``[row (y), col (x)]`` as :func:`free_grid` returns it. Under
    ``monotone="+y"`` only moves that never decrease the row are allowed, so the path's y never
    decreases; ``"-y"``, ``"+x"`` (col never decreases), ``"-x"`` analogously. Monotone searches
    sweep the grid row by row with numpy (milliseconds); the unrestricted one is a pure-Python
    breadth-first search (tens of milliseconds on a 320 x 320 grid).

    Raises:
        ValueError: for an unknown ``monotone`` or a blocked or out-of-grid end cell.
    """
    _check_monotone(monotone)
    rows, cols = grid.shape
    for label, (r, c) in (("start_cell", start_cell), ("goal_cell", goal_cell)):
        if not (0 <= r < rows and 0 <= c < cols) or not grid[r, c]:
            raise ValueError(f"{label} {(r, c)} is outside the {rows} x {cols} grid or blocked")
    if monotone is not None:
        g, (m0, m1) = _to_plus_y(grid, [start_cell, goal_cell], monotone)
        return _monotone_sweep(g, m0, m1)
    # Flattened BFS on a grid padded with a blocked border, so neighbours need no bounds checks.
    padded = np.zeros((rows + 2, cols + 2), dtype=bool)
    padded[1:-1, 1:-1] = grid
    stride = cols + 2
    free = padded.ravel().tolist()
    offsets = [dr * stride + dc for dr, dc in _moves(None)]
    src = (start_cell[0] + 1) * stride + start_cell[1] + 1
    dst = (goal_cell[0] + 1) * stride + goal_cell[1] + 1
    free[src] = False
    queue = deque([src])
    while queue:
        i = queue.popleft()
        if i == dst:
            return True
        for o in offsets:
            j = i + o
            if free[j]:
                free[j] = False
                queue.append(j)
    return False


def grid_path_exists(workspace: Workspace, monotone: Monotone = None,
                     cell_m: float = DEFAULT_CELL_M, margin_m: float = 0.0,
                     known_only: bool = False, approx: Approx = "centre",
                     start: Point2 | None = None, goal: Point2 | None = None) -> bool:
    """Whether an 8-connected grid path joins the start and goal cells on :func:`free_grid`.

    With ``monotone="+y"`` only moves whose y never decreases are allowed (so the path's y never
    decreases); ``"-y"``, ``"+x"``, ``"-x"`` analogously (see :func:`cells_connected`). For a
    start-to-goal path only the direction from start toward goal can hold: with the goal above
    the start, ``"-y"`` is trivially false.

    Use ``approx="under"`` to certify that a path exists and ``approx="over"`` to certify that
    none does (see :func:`free_grid`).

    Args:
        workspace: The workspace.
        monotone: ``None`` or one of ``"+x"``, ``"-x"``, ``"+y"``, ``"-y"``.
        cell_m: Grid cell size [m].
        margin_m: Extra clearance beyond the robot radius [m].
        known_only: Use only the obstacles on the a-priori map.
        approx: Grid approximation, see :func:`free_grid`.
        start: Path start (default the workspace start) [m].
        goal: Path end (default the workspace goal) [m].

    Raises:
        ValueError: if the start or goal cell is not free at this margin and approximation.
    """
    _check_monotone(monotone)
    grid = free_grid(workspace, cell_m, margin_m, known_only, approx)
    _, _, c0, c1 = _endpoints(workspace, grid, cell_m, start, goal)
    return cells_connected(grid, c0, c1, monotone)


def grid_shortest_path(workspace: Workspace, monotone: Monotone = None,
                       cell_m: float = DEFAULT_CELL_M, margin_m: float = 0.0,
                       known_only: bool = False, approx: Approx = "centre",
                       start: Point2 | None = None, goal: Point2 | None = None
                       ) -> list[Point2] | None:
    """The shortest 8-connected grid path from start to goal (A*, octile metric), or ``None``.

    The path is ``[start, centres of the cells visited..., goal]`` [m]. Its length is at most
    about 8 % above the continuous shortest path at the same clearance (the 8-connected metric);
    :func:`smooth_path` shortens it. Under ``monotone`` the cell centres are monotone; the first
    and last legs (inside the start and goal cells) may go back by less than half a cell.
    Arguments as in :func:`grid_path_exists`; with ``approx="under"`` every leg is
    collision-free at ``margin_m``. Pure-Python A*: up to ~0.5 s at 0.05 m.

    Raises:
        ValueError: if the start or goal cell is not free at this margin and approximation.
    """
    _check_monotone(monotone)
    grid = free_grid(workspace, cell_m, margin_m, known_only, approx)
    p0, p1, c0, c1 = _endpoints(workspace, grid, cell_m, start, goal)
    rows, cols = grid.shape
    stride = cols + 2
    padded = np.zeros((rows + 2, cols + 2), dtype=bool)
    padded[1:-1, 1:-1] = grid
    free = padded.ravel().tolist()
    steps = [(dr * stride + dc, _SQRT2 if dr and dc else 1.0) for dr, dc in _moves(monotone)]
    src = (c0[0] + 1) * stride + c0[1] + 1
    dst = (c1[0] + 1) * stride + c1[1] + 1
    gr, gc = divmod(dst, stride)

    def heuristic(i: int) -> float:
        r, c = divmod(i, stride)
        dr, dc = abs(r - gr), abs(c - gc)
        return (_SQRT2 - 1.0) * min(dr, dc) + max(dr, dc)

    best = {src: 0.0}
    came: dict[int, int] = {}
    heap = [(heuristic(src), 0.0, src)]
    closed: set[int] = set()
    while heap:
        _, g, i = heapq.heappop(heap)
        if i in closed:
            continue
        if i == dst:
            break
        closed.add(i)
        for o, cost in steps:
            j = i + o
            if not free[j] or j in closed:
                continue
            ng = g + cost
            if ng < best.get(j, math.inf):
                best[j] = ng
                came[j] = i
                heapq.heappush(heap, (ng + heuristic(j), ng, j))
    else:
        return None
    chain = [dst]
    while chain[-1] != src:
        chain.append(came[chain[-1]])
    chain.reverse()
    centres = [cell_centre(i // stride - 1, i % stride - 1, cell_m) for i in chain]
    return [p0, *centres, p1]


def path_length(path: Sequence[Point2]) -> float:
    """Length of a polyline [m]."""
    return float(sum(math.dist(a, b) for a, b in itertools.pairwise(path)))


def smooth_path(workspace: Workspace, path: Sequence[Point2], margin_m: float = 0.0,
                known_only: bool = False) -> list[Point2]:
    """Shorten a polyline by greedy shortcuts that keep ``margin_m`` of clearance.

    From each kept vertex the path jumps to the farthest later vertex reachable by a straight
    leg outside :func:`inflated_obstacles` at ``margin_m`` (tried from the end backward, so
    about ``len(path)`` segment tests per kept vertex). The result stays within the input's
    vertices, so it is near, not at, the continuous shortest path (a few per cent longer on
    a 0.05 m grid path). A chord of a monotone polyline is monotone, so monotonicity is
    preserved. Legs of the input that are themselves blocked are kept.
    """
    if len(path) <= 2:
        return list(path)
    region = inflated_obstacles(workspace, margin_m, known_only)
    shapely.prepare(region)

    def clear(a: Point2, b: Point2) -> bool:
        return not region.intersects(LineString([a, b]))

    out = [path[0]]
    i = 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and not clear(path[i], path[j]):
            j -= 1
        out.append(path[j])
        i = j
    return out
