"""The one grid search: multi-source cost-to-go with parents, on the 8-connected grid.

Every grid question of the package is read off one compiled Dijkstra search
(:mod:`hvff_gym.planning._search_kernel`): the cost-to-go field (the oracle's search from
the goal, :class:`~hvff_gym.planning.distance_field.GoalDistanceField`), shortest paths
(follow the parents), and connectivity (is the cost finite), optionally restricted to paths
that are monotone in x or y (the Table 2 question: Geisler's GA moves row by row, so it can
only find paths whose y never decreases).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from hvff_gym.planning.grid import (
    DEFAULT_CELL_M,
    Approx,
    BoolGrid,
    Cell,
    cell_centre,
    free_grid,
    point_to_cell,
)
from hvff_gym.planning.scene import Point2, Scene

Monotone = Literal[None, "+x", "-x", "+y", "-y"]
"""A monotonicity restriction on grid paths: ``"+y"`` means y never decreases along the
path, ``"-x"`` means x never increases, ``None`` means unrestricted."""

MONOTONE_VALUES: tuple[Monotone, ...] = (None, "+x", "-x", "+y", "-y")
SOURCE = -2
""":attr:`CostToGo.parent` of a source cell."""

_SQRT2 = math.sqrt(2.0)


def moves(monotone: Monotone = None) -> list[tuple[int, int]]:
    """The 8-connected ``(d_row, d_col)`` moves a path may make under ``monotone``, in the
    order ``d_row``, then ``d_col``, from -1 to 1.

    Raises:
        ValueError: for an unknown ``monotone``.
    """
    if monotone not in MONOTONE_VALUES:
        raise ValueError(f"monotone must be one of {MONOTONE_VALUES}, got {monotone!r}")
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


@dataclass(frozen=True)
class CostToGo:
    """A search toward a set of source cells (read-only arrays).

    Attributes:
        cost_cells: ``[row, col]`` least octile path length to a source [cells], counting
            the source's starting cost; inf where no path reaches.
        parent: ``[row, col]`` flat index ``row * cols + col`` of the next cell on the way,
            :data:`SOURCE` at a source, -1 where unreached.
        monotone: The restriction the paths obey, in the direction toward the source.
    """

    cost_cells: npt.NDArray[np.float64]
    parent: npt.NDArray[np.int64]
    monotone: Monotone

    def path_from(self, cell: Cell) -> list[Cell] | None:
        """The cells from ``cell`` to its source, both included; None if unreached."""
        cols = self.parent.shape[1]
        flat = self.parent.ravel()
        i = cell[0] * cols + cell[1]
        if flat[i] == -1:
            return None
        chain = [i]
        while (nxt := int(flat[chain[-1]])) != SOURCE:
            chain.append(nxt)
        return [divmod(k, cols) for k in chain]


def cost_to_go(
    grid: BoolGrid,
    sources: Sequence[tuple[Cell, float]],
    monotone: Monotone = None,
    stop_cell: Cell | None = None,
) -> CostToGo:
    """Dijkstra from ``sources`` over the free cells of ``grid`` (8-connected, octile).

    Args:
        grid: Free cells, ``[row, col]``.
        sources: ``(cell, starting cost [cells])`` pairs; a path ends at one of them.
        monotone: Restrict paths *toward* the sources (``"+y"``: y never decreases on the
            way to a source).
        stop_cell: Stop once this cell is settled: its cost and path are final, other cells'
            may not be.

    Ties break by ``(cost, row, col)``: the result equals a Python ``heapq`` search of
    ``(cost, flat index)`` bit for bit.
    """
    from hvff_gym.planning._search_kernel import cost_to_go as kernel

    steps = moves(monotone)
    cols = grid.shape[1]
    # The kernel expands from a cell nearer a source to its predecessor on a path.
    dr = np.array([-a for a, _ in steps], dtype=np.int64)
    dc = np.array([-b for _, b in steps], dtype=np.int64)
    step_cost = np.array([_SQRT2 if a and b else 1.0 for a, b in steps], dtype=np.float64)
    flat = np.array([r * cols + c for (r, c), _ in sources], dtype=np.int64)
    start_cost = np.array([d for _, d in sources], dtype=np.float64)
    stop = -1 if stop_cell is None else stop_cell[0] * cols + stop_cell[1]
    cost, parent = kernel(
        np.ascontiguousarray(grid, dtype=np.bool_), flat, start_cost, dr, dc, step_cost, stop
    )
    cost.flags.writeable = False
    parent.flags.writeable = False
    return CostToGo(cost, parent, monotone)


def _check_cells(grid: BoolGrid, **cells: Cell) -> None:
    rows, cols = grid.shape
    for label, (r, c) in cells.items():
        if not (0 <= r < rows and 0 <= c < cols) or not grid[r, c]:
            raise ValueError(f"{label} {(r, c)} is outside the {rows} x {cols} grid or blocked")


def shortest_cell_path(
    grid: BoolGrid, start_cell: Cell, goal_cell: Cell, monotone: Monotone = None
) -> list[Cell] | None:
    """A shortest 8-connected path of free cells from ``start_cell`` to ``goal_cell``.

    Under ``monotone="+y"`` the path's row never decreases; ``"-y"``, ``"+x"`` (col never
    decreases), ``"-x"`` analogously. None if there is no such path.

    Raises:
        ValueError: for an unknown ``monotone`` or a blocked or out-of-grid end cell.
    """
    moves(monotone)
    _check_cells(grid, start_cell=start_cell, goal_cell=goal_cell)
    field = cost_to_go(grid, [(goal_cell, 0.0)], monotone, stop_cell=start_cell)
    return field.path_from(start_cell)


def cells_connected(
    grid: BoolGrid, start_cell: Cell, goal_cell: Cell, monotone: Monotone = None
) -> bool:
    """Whether an 8-connected path of free cells joins two cells of ``grid`` (see
    :func:`shortest_cell_path` for ``monotone``).

    Raises:
        ValueError: for an unknown ``monotone`` or a blocked or out-of-grid end cell.
    """
    return shortest_cell_path(grid, start_cell, goal_cell, monotone) is not None


def _end_cells(
    scene: Scene, grid: BoolGrid, cell_m: float, start_xy: Point2, goal_xy: Point2
) -> tuple[Cell, Cell]:
    shape = (int(grid.shape[0]), int(grid.shape[1]))
    c0 = point_to_cell(start_xy, cell_m, shape)
    c1 = point_to_cell(goal_xy, cell_m, shape)
    for label, p, c in (("start", start_xy, c0), ("goal", goal_xy, c1)):
        if not grid[c]:
            raise ValueError(
                f"{scene.source}: {label} {p} lies in a blocked grid cell {c} "
                f"at this margin/approximation; use a smaller margin_m or cell_m"
            )
    return c0, c1


def shortest_path(
    scene: Scene,
    start_xy: Point2,
    goal_xy: Point2,
    monotone: Monotone = None,
    cell_m: float = DEFAULT_CELL_M,
    margin_m: float = 0.0,
    approx: Approx = "centre",
) -> list[Point2] | None:
    """The shortest 8-connected grid path from start to goal on :func:`free_grid`, or None.

    The path is ``[start, centres of the cells visited..., goal]`` [m]. Its length is at
    most about 8 % above the continuous shortest path at the same clearance (the octile
    metric); :func:`~hvff_gym.planning.paths.smooth_path` shortens it. Under ``monotone``
    the cell centres are monotone; the first and last legs (inside the start and goal
    cells) may go back by less than half a cell. With ``approx="under"`` every leg is
    collision-free at ``margin_m``.

    Args:
        scene: The scene.
        start_xy: Path start [m].
        goal_xy: Path end [m].
        monotone: ``None`` or one of ``"+x"``, ``"-x"``, ``"+y"``, ``"-y"``.
        cell_m: Grid cell size [m].
        margin_m: Extra clearance beyond the robot radius [m].
        approx: Grid approximation, see :func:`free_grid`.

    Raises:
        ValueError: if the start or goal cell is not free at this margin and approximation.
    """
    moves(monotone)
    grid = free_grid(scene, cell_m, margin_m, approx)
    c0, c1 = _end_cells(scene, grid, cell_m, start_xy, goal_xy)
    cells = shortest_cell_path(grid, c0, c1, monotone)
    if cells is None:
        return None
    return [start_xy, *(cell_centre(r, c, cell_m) for r, c in cells), goal_xy]


def path_exists(
    scene: Scene,
    start_xy: Point2,
    goal_xy: Point2,
    monotone: Monotone = None,
    cell_m: float = DEFAULT_CELL_M,
    margin_m: float = 0.0,
    approx: Approx = "centre",
) -> bool:
    """Whether :func:`shortest_path` finds a path (same arguments).

    Use ``approx="under"`` to certify that a path exists and ``approx="over"`` to certify
    that none does. For a start-to-goal path only the direction from start toward goal can
    hold: with the goal above the start, ``"-y"`` is trivially false.

    Raises:
        ValueError: if the start or goal cell is not free at this margin and approximation.
    """
    return shortest_path(scene, start_xy, goal_xy, monotone, cell_m, margin_m, approx) is not None
