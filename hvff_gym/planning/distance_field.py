"""Geodesic distance to the goal: path length around the obstacles, not through them.

The straight-line distance to the goal is what makes concave traps traps: it keeps
decreasing into the pocket. :class:`GoalDistanceField` measures instead the length of the
shortest collision-free path of the robot's centre to the goal, on the occupancy grid of
:func:`hvff_gym.planning.grid.free_grid` (8-connected, octile metric) searched once from the
goal (:func:`hvff_gym.planning.search.cost_to_go`). The env uses it for the
``progress_metric="geodesic"`` reward (a potential-based shaping in the sense of Ng, Harada
and Russell 1999), and anyone may use it to measure how far a robot still has to go.

Querying a point costs a few microseconds: the lower envelope, over the 3 x 3 cells around
the point, of (cell's path length + straight distance from the point to the cell centre),
which is continuous across cells; it errs by at most one cell diagonal near the goal and
by the octile metric's <= 8.3 % elsewhere.
"""

from __future__ import annotations

import math

import numpy as np

from hvff_gym.planning.grid import cell_centre, free_grid, point_to_cell
from hvff_gym.planning.scene import Point2, Scene
from hvff_gym.planning.search import cost_to_go

DEFAULT_FIELD_CELL_M = 0.1
"""Grid cell of the distance field [m]."""

_SOURCE_SEARCH_CELLS = 3


class GoalDistanceField:
    """Shortest collision-free path length from any point to a goal [m].

    Args:
        scene: The scene; every obstacle in it counts (the env passes all of them, the
            ground truth of the simulation, not the robot's knowledge).
        goal_xy: The goal [m].
        cell_m: Grid cell [m].
        margin_m: Clearance beyond the robot radius that a path keeps [m].

    Raises:
        ValueError: if no free cell lies within three cells of the goal.
    """

    def __init__(
        self,
        scene: Scene,
        goal_xy: Point2,
        *,
        cell_m: float = DEFAULT_FIELD_CELL_M,
        margin_m: float = 0.0,
    ) -> None:
        self.scene = scene
        self.goal_xy = (float(goal_xy[0]), float(goal_xy[1]))
        self.cell_m = float(cell_m)
        free = free_grid(scene, self.cell_m, margin_m)
        gr, gc = point_to_cell(self.goal_xy, self.cell_m, (free.shape[0], free.shape[1]))
        source = self._nearest_free(free, gr, gc)
        if source is None:
            raise ValueError(
                f"GoalDistanceField: no free cell within "
                f"{_SOURCE_SEARCH_CELLS} cells of the goal {self.goal_xy} in "
                f"{scene.source}; move the goal away from obstacles"
            )
        sr, sc, source_cost = source
        cost = cost_to_go(free, [((sr, sc), source_cost)]).cost_cells * self.cell_m
        cost.flags.writeable = False
        self.cost_m: np.ndarray = cost
        """Path length from each cell centre to the goal [m], ``[row, col]``; inf if
        blocked."""

    def _nearest_free(self, free: np.ndarray, gr: int, gc: int) -> tuple[int, int, float] | None:
        return nearest_free_cell(free, self.goal_xy, self.cell_m, gr, gc)

    def distance_m(self, x: float, y: float) -> float:
        """Path length from ``(x, y)`` to the goal [m]; inf if no free cell is adjacent."""
        return cost_at_m(self.cost_m, self.cell_m, x, y)


def nearest_free_cell(
    free: np.ndarray, goal_xy: Point2, cell_m: float, gr: int, gc: int
) -> tuple[int, int, float] | None:
    """The free cell within :data:`_SOURCE_SEARCH_CELLS` of the goal's cell ``(gr, gc)``
    nearest the goal, and its distance to the goal [cells]; None if there is none (the
    source of a cost-to-go search from the goal)."""
    rows, cols = free.shape
    best: tuple[int, int, float] | None = None
    k = _SOURCE_SEARCH_CELLS
    for r in range(max(gr - k, 0), min(gr + k + 1, rows)):
        for c in range(max(gc - k, 0), min(gc + k + 1, cols)):
            if free[r, c]:
                cx, cy = cell_centre(r, c, cell_m)
                d = math.hypot(cx - goal_xy[0], cy - goal_xy[1]) / cell_m
                if best is None or d < best[2]:
                    best = (r, c, d)
    return best


def cost_at_m(cost_m: np.ndarray, cell_m: float, x: float, y: float) -> float:
    """Path length from ``(x, y)`` [m] over a cost-to-go array ``cost_m`` ``[row, col]``
    of ``cell_m`` cells: the least of (a cell's cost + the distance to its centre) over the
    3 x 3 cells around the point; inf if none of them is reached."""
    cell = cell_m
    rows, cols = cost_m.shape
    col = min(max(int(x / cell), 0), cols - 1)
    row = min(max(int(y / cell), 0), rows - 1)
    best = math.inf
    for r in range(max(row - 1, 0), min(row + 2, rows)):
        cy = (r + 0.5) * cell
        for c in range(max(col - 1, 0), min(col + 2, cols)):
            base = cost_m[r, c]
            if base < best:
                d = base + math.hypot((c + 0.5) * cell - x, cy - y)
                if d < best:
                    best = d
    return float(best)
