"""Local minima of the straight-line distance to a target over the free cells, and basins.

A potential field pulled toward a target (VFF: Models 20-21, with repulsion keeping it off
the obstacles) comes to rest where no nearby free position is closer to the target: a local
minimum of the Euclidean goal distance restricted to the free space. On the occupancy grid
of the robot centre (:func:`hvff_gym.planning.grid.free_grid`) such a minimum is a free cell
none of whose free 8-neighbours is closer. :func:`descent_field` follows, from every free
cell, the steepest descent (the closest free neighbour) to where it ends, by pointer
doubling in numpy: a few milliseconds on a 160 x 160 grid, whatever forms the minimum (a
concave pocket, a field-wall corner, separate bars, a flat face met head-on, a gap too
narrow at the grid's margin).

Geometry only: a grid in, arrays out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hvff_gym.planning.grid import BoolGrid, cell_centre, point_to_cell
from hvff_gym.planning.scene import Point2

_NEIGHBOURS = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)]


@dataclass(frozen=True)
class DescentField:
    """Steepest descent of the distance to ``target_xy`` over the free cells of a grid.

    Attributes:
        target_xy: The target [m].
        cell_m: Grid cell [m].
        distance_m: ``[row, col]`` straight-line distance from each cell centre to the
            target [m]; inf at blocked cells.
        end: ``[row, col]`` flat index of the cell where the descent from that cell ends
            (a local minimum); -1 at blocked cells.
    """

    target_xy: Point2
    cell_m: float
    distance_m: npt.NDArray[np.float64]
    end: npt.NDArray[np.int64]

    def end_of(self, point: Point2, free: BoolGrid) -> tuple[Point2, float] | None:
        """Where the descent from ``point`` ends and its distance to the target [m]; the
        nearest free cell within 5 cells stands in for a blocked one; None if none is."""
        rows, cols = self.end.shape
        r0, c0 = point_to_cell(point, self.cell_m, (rows, cols))
        best: tuple[float, int, int] | None = None
        for r in range(max(r0 - 5, 0), min(r0 + 6, rows)):
            for c in range(max(c0 - 5, 0), min(c0 + 6, cols)):
                if free[r, c]:
                    d = math.hypot(r - r0, c - c0)
                    if best is None or d < best[0]:
                        best = (d, r, c)
        if best is None:
            return None
        er, ec = divmod(int(self.end[best[1], best[2]]), cols)
        return cell_centre(er, ec, self.cell_m), float(self.distance_m[er, ec])

    def minima(self) -> npt.NDArray[np.int64]:
        """``(K, 2)`` ``(row, col)`` of every local minimum (a descent ends there)."""
        cols = self.end.shape[1]
        flat = np.unique(self.end[self.end >= 0])
        return np.stack(np.divmod(flat, cols), axis=1) if flat.size else np.zeros((0, 2), int)


def descent_field(free: BoolGrid, cell_m: float, target_xy: Point2) -> DescentField:
    """The :class:`DescentField` of ``free`` toward ``target_xy`` (see the module docstring).

    A cell moves to its closest free 8-neighbour if that one is closer to the target by more
    than 1e-9 m, else it is a minimum; ties go to the first neighbour in row-major order.
    """
    rows, cols = free.shape
    xs = (np.arange(cols) + 0.5) * cell_m - target_xy[0]
    ys = (np.arange(rows) + 0.5) * cell_m - target_xy[1]
    dist = np.hypot(xs[None, :], ys[:, None])
    dist[~free] = np.inf
    padded = np.pad(dist, 1, constant_values=np.inf)
    best = dist.copy()
    nxt = np.arange(rows * cols, dtype=np.int64).reshape(rows, cols)
    index = nxt.copy()
    for dr, dc in _NEIGHBOURS:
        shifted = padded[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]
        better = shifted < best - 1e-9
        best = np.where(better, shifted, best)
        nxt = np.where(better, index + dr * cols + dc, nxt)
    flat = nxt.ravel()
    # Pointer doubling: after k rounds every cell points 2^k steps down its descent.
    for _ in range(max(1, math.ceil(math.log2(rows * cols + 1)) + 1)):
        jumped = flat[flat]
        if np.array_equal(jumped, flat):
            break
        flat = jumped
    end = flat.reshape(rows, cols).copy()
    end[~free] = -1
    dist.flags.writeable = False
    end.flags.writeable = False
    return DescentField(
        target_xy=(float(target_xy[0]), float(target_xy[1])),
        cell_m=cell_m,
        distance_m=dist,
        end=end,
    )
