"""The occupancy grid the genetic-algorithm planners search: the KNOWN map only.

A cell is free when the robot, centred at the cell's centre, keeps more than
``robot_radius + margin_m`` from every known obstacle and wall: the ``"centre"`` rule of
the one grid, :func:`hvff_gym.planning.grid.free_grid`, on ``known_map.scene()`` (the
known obstacles only, so that no unknown obstacle can leak in).

Cell size is a documented choice (:data:`DEFAULT_CELL_M`): Geisler and Manikas (2002) and
Sedighi et al. (2004) planned on a 16 x 16 grid, which on our 16 m workspaces is 1 m cells.
At that size a 1.0-1.2 m passage is open only if a cell centre happens to fall in its free
band, ``gap - 2 (radius + margin)`` = 0.3-0.5 m wide; on the shipped workspaces they happen
to (start and goal stay connected), but the paths are coarse and any shift of the map can
close a passage, so 1 m cells are an option (``cell_m=1.0``), not the default.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.planning.grid import Cell, cell_centre, free_grid, point_to_cell
from hvff_gym.planning.scene import Point2

DEFAULT_CELL_M = 0.25
"""Default GA grid cell [m]: 64 x 64 cells on a 16 m field. A 1.0 m passage leaves a free
band of 0.3 m for the robot centre at the default margin, which always holds a row or
column of cell centres 0.25 m apart; 1 m cells (the original papers' 16 x 16) need not."""

DEFAULT_MARGIN_M = 0.1
"""Clearance beyond the robot radius kept by free cells [m]. Small enough that the
workspaces' 1.0 m passages stay open (``1.0 - 2 * (0.25 + 0.1) = 0.3`` m of free band),
large enough, with the tracker's cross-track error of a few centimetres on straight legs,
that the driven path does not touch an obstacle."""

__all__ = ["DEFAULT_CELL_M", "DEFAULT_MARGIN_M", "Cell", "PlanningGrid", "planning_grid"]


@dataclass(frozen=True, eq=False)
class PlanningGrid:
    """A read-only occupancy grid of the robot centre on the known map.

    Attributes:
        free: ``free[row, col]`` is True where the robot may be centred.
        cell_m: Cell size [m].
        margin_m: Clearance beyond the robot radius that free cells keep [m].
        blocked_cumsum: ``blocked_cumsum[r, c]`` = blocked cells in row ``r`` left of
            column ``c`` (shape ``(rows, cols + 1)``), for O(1) counts of a run of a row.
        free_cells: ``(K, 2)`` array of the free cells' ``(row, col)``.
    """

    free: np.ndarray
    cell_m: float
    margin_m: float
    blocked_cumsum: np.ndarray
    free_cells: np.ndarray

    @classmethod
    def from_free(cls, free: np.ndarray, cell_m: float, margin_m: float) -> PlanningGrid:
        """The grid of a ``(rows, cols)`` free mask: its per-row prefix sums of blocked
        cells and its free cells derived, every array copied and read-only.

        Args:
            free: ``free[row, col]`` True where the robot may be centred.
            cell_m: Cell size [m].
            margin_m: Clearance beyond the robot radius that free cells keep [m].
        """
        free = np.array(free, dtype=bool, order="C")
        rows, cols = free.shape
        cumsum = np.zeros((rows, cols + 1), dtype=np.int64)
        cumsum[:, 1:] = np.cumsum(~free, axis=1)
        free_cells = np.argwhere(free).astype(np.int64)
        for a in (free, cumsum, free_cells):
            a.flags.writeable = False
        return cls(
            free=free,
            cell_m=float(cell_m),
            margin_m=float(margin_m),
            blocked_cumsum=cumsum,
            free_cells=free_cells,
        )

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        return (int(self.free.shape[0]), int(self.free.shape[1]))

    def cell_of(self, point: Point2) -> Cell:
        """The cell containing ``point`` [m], clipped into the grid."""
        return point_to_cell(point, self.cell_m, self.shape)

    def centre(self, cell: Cell) -> Point2:
        """The centre ``(x, y)`` [m] of ``cell``."""
        return cell_centre(cell[0], cell[1], self.cell_m)

    def nearest_free(self, cell: Cell) -> Cell | None:
        """``cell`` if free, else the nearest free cell within 3 cells, else None."""
        if self.free[cell]:
            return cell
        if self.free_cells.shape[0] == 0:
            return None
        d = np.abs(self.free_cells - np.asarray(cell)).max(axis=1)
        k = int(np.argmin(d))
        if d[k] > 3:
            return None
        return (int(self.free_cells[k, 0]), int(self.free_cells[k, 1]))

    def segment_blocked(self, a: Cell, b: Cell) -> int:
        """Blocked samples on the straight segment between the centres of ``a`` and ``b``.

        The segment is sampled every third of a cell (both ends included) and each sample
        is judged by the cell it falls in: 0 means every cell the segment visits at that
        resolution is free (a sampled supercover; a cut across the very corner of a
        blocked cell can be missed, which the margin absorbs).
        """
        (r0, c0), (r1, c1) = a, b
        n = int(3 * max(abs(r1 - r0), abs(c1 - c0))) + 1
        t = np.linspace(0.0, 1.0, n + 1)
        rows = np.floor(r0 + 0.5 + t * (r1 - r0)).astype(np.int64)
        cols = np.floor(c0 + 0.5 + t * (c1 - c0)).astype(np.int64)
        return int(np.count_nonzero(~self.free[rows, cols]))


def _check(cell_m: float, margin_m: float) -> None:
    if not (isinstance(cell_m, (int, float)) and math.isfinite(cell_m) and 0.0 < cell_m <= 2.0):
        raise ValueError(
            f"GA grid: cell_m must be in (0, 2] m, got {cell_m!r}; use e.g. "
            f"{DEFAULT_CELL_M} (or 1.0 for the original papers' 16 x 16 grid)"
        )
    if not (isinstance(margin_m, (int, float)) and math.isfinite(margin_m) and margin_m >= 0.0):
        raise ValueError(f"GA grid: margin_m must be a finite number >= 0, got {margin_m!r}")


@functools.lru_cache(maxsize=32)
def planning_grid(
    known_map: KnownMap, cell_m: float = DEFAULT_CELL_M, margin_m: float = DEFAULT_MARGIN_M
) -> PlanningGrid:
    """The occupancy grid of ``known_map`` (cached per map, cell and margin).

    Raises:
        ValueError: for a cell size outside ``(0, 2]`` m or a negative margin.
    """
    _check(cell_m, margin_m)
    return PlanningGrid.from_free(free_grid(known_map.scene(), cell_m, margin_m), cell_m, margin_m)
