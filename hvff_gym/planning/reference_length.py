"""The oracle's planning half and the benchmark's reference length for path efficiency.

:func:`plan_path` plans the shortest path over a scene at a safety margin: a search on the
occupancy grid of :func:`hvff_gym.planning.grid.free_grid` (8-connected, octile metric),
shortened by :func:`hvff_gym.planning.paths.smooth_path`. Instead of an A* per episode it
runs one search *from the goal* over the whole grid (:func:`~hvff_gym.planning.search.cost_to_go`)
and caches it, with the grid, per (scene, margin, cell size, goal): every start of every
trial then reads its path off the cached search in well under a millisecond, and only the
smoothing (tens of ms) is per episode. The grid path has exactly the A* length (both are
optimal on the same graph). :func:`shortest_feasible_length_m` is the benchmark's
reference length; :class:`hvff_gym.policies.oracle.PathFollowerPolicy` drives the plan.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from hvff_gym.planning.cspace import clearance_m, segment_clear
from hvff_gym.planning.grid import DEFAULT_CELL_M, cached_free_grid, cell_centre, point_to_cell
from hvff_gym.planning.paths import path_length, smooth_path
from hvff_gym.planning.scene import Point2, Scene
from hvff_gym.planning.search import SOURCE, CostToGo, cost_to_go

DEFAULT_MARGIN_M = 0.25
"""Clearance kept beyond the robot's radius when planning [m]. The shipped workspaces are
all solvable at this margin (``tests/test_workspaces.py``), and it is more than the
tracker's worst cross-track error, so the planned path can be driven without contact."""


@dataclass(frozen=True)
class PlannedPath:
    """A planned path and how it was obtained.

    Attributes:
        points: The smoothed path ``(K, 2)`` [m], from the start to the goal.
        length_m: Its length [m].
        grid_length_m: Length of the grid path before smoothing [m] (the A* length).
        margin_m: The margin actually planned with [m]; below ``requested_margin_m`` only
            if no path exists at the requested one.
        requested_margin_m: The margin asked for [m].
        start_connected: The start lay within the margin of an obstacle, so the path begins
            with a straight leg to the best reachable free cell, clear at half the start's
            clearance (the leg moves away from the obstacle).
        goal_connected: The same for the goal, at the path's end.
    """

    points: np.ndarray
    length_m: float
    grid_length_m: float
    margin_m: float
    requested_margin_m: float
    start_connected: bool
    goal_connected: bool


def _connector_margin(scene: Scene, point: Point2, margin_m: float) -> float:
    """Margin for a connector leg from a point that is closer than ``margin_m`` to an edge."""
    spare = clearance_m(scene, point) - scene.robot_radius_m
    return min(margin_m, 0.5 * spare)


def _candidates(
    grid: np.ndarray, point: Point2, cell_m: float, radius_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Free cells within ``radius_m`` of ``point``: rows, cols and distances [m]."""
    rows, cols = grid.shape
    r0 = max(math.floor((point[1] - radius_m) / cell_m), 0)
    r1 = min(math.floor((point[1] + radius_m) / cell_m) + 1, rows)
    c0 = max(math.floor((point[0] - radius_m) / cell_m), 0)
    c1 = min(math.floor((point[0] + radius_m) / cell_m) + 1, cols)
    rr, cc = np.nonzero(grid[r0:r1, c0:c1])
    rr, cc = rr + r0, cc + c0
    d = np.hypot((cc + 0.5) * cell_m - point[0], (rr + 0.5) * cell_m - point[1])
    near = d <= radius_m
    return rr[near], cc[near], d[near]


@functools.lru_cache(maxsize=16)
def goal_cost_to_go(
    scene: Scene, margin_m: float, cell_m: float, goal_xy: Point2
) -> tuple[CostToGo, bool] | None:
    """The search from ``goal_xy`` over the grid at ``margin_m`` (cached), and whether the
    goal had to be joined by straight legs (it lies within the margin of an edge); None if
    it cannot be joined at all."""
    grid = cached_free_grid(scene, cell_m, margin_m)
    rows, cols = grid.shape
    gr, gc = point_to_cell(goal_xy, cell_m, (rows, cols))
    sources: list[tuple[tuple[int, int], float]] = []
    goal_connected = not grid[gr, gc]
    if not goal_connected:
        sources.append(((gr, gc), 0.0))
    else:
        # Join the goal to every nearby free cell that a straight leg reaches, at the cost
        # of that leg.
        leg_margin = _connector_margin(scene, goal_xy, margin_m)
        rr, cc, dd = _candidates(grid, goal_xy, cell_m, 2.0 * (margin_m + 2.0 * cell_m))
        for r, c, d in zip(rr.tolist(), cc.tolist(), dd.tolist(), strict=True):
            if segment_clear(scene, cell_centre(r, c, cell_m), goal_xy, leg_margin):
                sources.append(((r, c), d / cell_m))
    if not sources:
        return None
    return cost_to_go(grid, sources), goal_connected


def _grid_path(
    scene: Scene, start: Point2, goal: Point2, margin_m: float, cell_m: float
) -> tuple[list[Point2], bool, bool] | None:
    """``[start, cell centres..., goal]`` at ``margin_m``, or None if there is none."""
    found = goal_cost_to_go(scene, margin_m, cell_m, goal)
    if found is None:
        return None
    field, goal_connected = found
    grid = cached_free_grid(scene, cell_m, margin_m)
    cols = grid.shape[1]
    cost = field.cost_cells.ravel()
    sr, sc = point_to_cell(start, cell_m, (grid.shape[0], cols))
    first = sr * cols + sc
    start_connected = not grid[sr, sc]
    if start_connected or math.isinf(float(cost[first])):
        # Join the start to the reachable free cell that minimises leg + cost to go.
        leg_margin = _connector_margin(scene, start, margin_m)
        rr, cc, dd = _candidates(grid, start, cell_m, 2.0 * (margin_m + 2.0 * cell_m))
        flat = rr * cols + cc
        total = dd + cost[flat] * cell_m
        first = -1
        for k in np.argsort(total, kind="stable").tolist():
            if math.isinf(total[k]):
                break
            if segment_clear(scene, start, cell_centre(int(rr[k]), int(cc[k]), cell_m), leg_margin):
                first = int(flat[k])
                start_connected = True
                break
        if first < 0:
            return None
    parent = field.parent.ravel()
    chain = [first]
    while (nxt := int(parent[chain[-1]])) != SOURCE:
        chain.append(nxt)
    centres = [cell_centre(i // cols, i % cols, cell_m) for i in chain]
    return [start, *centres, goal], start_connected, goal_connected


def plan_path(
    scene: Scene,
    start_xy: Point2,
    goal_xy: Point2,
    margin_m: float = DEFAULT_MARGIN_M,
    cell_m: float = DEFAULT_CELL_M,
) -> PlannedPath:
    """The shortest path the oracle plans over every obstacle of ``scene``.

    An 8-connected grid path at ``margin_m`` beyond the robot radius (cached search from
    the goal), shortened by :func:`~hvff_gym.planning.paths.smooth_path` with the same
    margin. A start or goal closer than the margin to an edge is joined by a straight leg
    (see :class:`PlannedPath`). If no path exists at ``margin_m``, half of it and then 0 are
    tried; ``margin_m`` of the result says which was used.

    Args:
        scene: The scene, unknown obstacles included (``workspace.scene()``).
        start_xy: Start ``(x, y)`` [m].
        goal_xy: Goal ``(x, y)`` [m].
        margin_m: Clearance beyond the robot radius [m], >= 0.
        cell_m: Grid cell [m].

    Raises:
        ValueError: for a negative margin, or if no path exists even at margin 0.
    """
    if not (math.isfinite(margin_m) and margin_m >= 0.0):
        raise ValueError(f"plan_path: margin_m must be a finite number >= 0, got {margin_m!r}")
    start = (float(start_xy[0]), float(start_xy[1]))
    goal = (float(goal_xy[0]), float(goal_xy[1]))
    margins = [margin_m] + ([0.5 * margin_m, 0.0] if margin_m > 0.0 else [])
    for m in margins:
        found = _grid_path(scene, start, goal, m, cell_m)
        if found is None:
            continue
        raw, start_connected, goal_connected = found
        smooth = smooth_path(scene, raw, m)
        return PlannedPath(
            points=np.asarray(smooth, dtype=np.float64).reshape(-1, 2),
            length_m=path_length(smooth),
            grid_length_m=path_length(raw),
            margin_m=m,
            requested_margin_m=margin_m,
            start_connected=start_connected,
            goal_connected=goal_connected,
        )
    raise ValueError(
        f"{scene.source}: no collision-free path from {start} to {goal} for "
        f"a robot of radius {scene.robot_radius_m:g} m, even with no margin "
        f"(grid cell {cell_m:g} m); check the workspace with "
        f"hvff_gym.planning.search.path_exists or try a smaller cell_m"
    )


def shortest_feasible_length_m(
    scene: Scene,
    start_xy: Point2,
    goal_xy: Point2,
    margin_m: float = DEFAULT_MARGIN_M,
    cell_m: float = DEFAULT_CELL_M,
) -> float:
    """The benchmark's reference length for path efficiency [m]: the oracle's planned path.

    The path keeps ``margin_m`` (0.25 m by default) of clearance beyond the robot radius
    from every obstacle of ``scene`` and every wall: the clearance at which every shipped
    workspace is solvable, and at which the oracle drives its path without contact. It is a
    grid path smoothed by shortcuts (:func:`plan_path`), so it is an *upper bound* of the
    true shortest length at that margin (a few per cent above it, the smoothing keeping the
    grid's vertices) and a lower bound of nothing: a policy hugging obstacles more closely
    can be shorter, and have an efficiency above 1.

    Args:
        scene: The scene, every obstacle (``workspace.scene()``).
        start_xy: Start [m].
        goal_xy: Goal [m].
        margin_m: Clearance beyond the robot radius [m].
        cell_m: Grid cell [m].

    Raises:
        ValueError: if no path exists (see :func:`plan_path`), or if no path exists at
            ``margin_m`` itself (a reference length at a smaller margin would be unfair).
    """
    plan = plan_path(scene, start_xy, goal_xy, margin_m, cell_m)
    if plan.margin_m != margin_m:
        raise ValueError(
            f"{scene.source}: no path from {tuple(start_xy)} to {tuple(goal_xy)} "
            f"keeps margin_m={margin_m:g} m (one exists at {plan.margin_m:g} m); "
            f"pass a smaller margin_m"
        )
    return plan.length_m
