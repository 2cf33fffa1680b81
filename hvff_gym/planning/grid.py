"""The one occupancy grid of the robot centre, at any cell size.

Indexing: ``grid[row, col]`` with ``row`` the y index and ``col`` the x index; the cell
``(row, col)`` is the square ``[col*c, (col+1)*c] x [row*c, (row+1)*c]`` for cell size ``c``,
so row 0 is at the bottom (y up, as in the workspace frame, not as in an image).

A grid is approximate. The ``approx`` argument says in which direction, so that a conclusion
can be made certain: ``"under"`` under-approximates the free space (a path found is truly
collision-free, so "a path exists" is certain), ``"over"`` over-approximates it (so "no path
exists" is certain), ``"centre"`` samples cell centres only (neither is certain, errors are
bounded by half a cell diagonal of clearance).
"""

from __future__ import annotations

import functools
import math
from typing import Literal

import numpy as np
import numpy.typing as npt
import shapely

from hvff_gym.planning.cspace import inflated_obstacles
from hvff_gym.planning.scene import Point2, Scene

Approx = Literal["centre", "under", "over"]
"""How a grid cell is judged free: by its centre, so that the free space is
under-approximated (the whole cell is free), or so that it is over-approximated (some point
of the cell may be free)."""

BoolGrid = npt.NDArray[np.bool_]
"""A boolean occupancy grid indexed ``[row (y), col (x)]``."""

Cell = tuple[int, int]
"""A grid cell ``(row, col)``: row is the y index from the bottom, col the x index."""

DEFAULT_CELL_M = 0.05
"""Default grid cell size [m]: a tenth of the robot diameter, fine enough that a 1 m
passage is 20 cells wide."""

MAX_GRID_CELLS = 16_000_000
"""Most cells a grid may have (4000 x 4000: 128 MB of float costs per search)."""

APPROX_VALUES: tuple[Approx, ...] = ("centre", "under", "over")
_SQRT2 = math.sqrt(2.0)


def grid_shape(scene: Scene, cell_m: float = DEFAULT_CELL_M) -> tuple[int, int]:
    """``(rows, cols)`` of the grid covering the field (the last row/col may stick out).

    Raises:
        ValueError: for a cell size that is not a finite number > 0, or one so small that
            the grid would exceed :data:`MAX_GRID_CELLS`.
    """
    if not (
        isinstance(cell_m, (int, float))
        and not isinstance(cell_m, bool)
        and math.isfinite(cell_m)
        and cell_m > 0.0
    ):
        raise ValueError(
            f"{scene.source}: cell_m must be a finite number > 0 [m], got "
            f"{cell_m!r}; use e.g. {DEFAULT_CELL_M}"
        )
    w, h = scene.size_m
    rows, cols = math.ceil(h / cell_m - 1e-9), math.ceil(w / cell_m - 1e-9)
    if rows * cols > MAX_GRID_CELLS:
        raise ValueError(
            f"{scene.source}: cell_m={cell_m!r} m gives a {rows} x {cols} grid "
            f"on the {w:g} x {h:g} m field, more than MAX_GRID_CELLS="
            f"{MAX_GRID_CELLS}; use cell_m >= "
            f"{math.sqrt(w * h / MAX_GRID_CELLS):.3g}"
        )
    return (rows, cols)


def point_to_cell(point: Point2, cell_m: float, shape: tuple[int, int]) -> Cell:
    """The ``(row, col)`` of the cell containing ``point``, clipped into a grid of ``shape``.

    ``row = floor(y / cell_m)`` (the y index), ``col = floor(x / cell_m)`` (the x index).
    """
    row = min(max(math.floor(point[1] / cell_m), 0), shape[0] - 1)
    col = min(max(math.floor(point[0] / cell_m), 0), shape[1] - 1)
    return (row, col)


def cell_centre(row: int, col: int, cell_m: float) -> Point2:
    """The centre ``(x, y)`` [m] of the cell ``(row, col)``."""
    return ((col + 0.5) * cell_m, (row + 0.5) * cell_m)


def free_grid(
    scene: Scene, cell_m: float = DEFAULT_CELL_M, margin_m: float = 0.0, approx: Approx = "centre"
) -> BoolGrid:
    """Occupancy grid of the robot centre: ``True`` where the robot may be (a new array).

    Indexed ``grid[row, col]`` (see :func:`point_to_cell`, :func:`cell_centre`), shape
    :func:`grid_shape`. With ``c`` the cell size, ``h = c / sqrt(2)`` half its diagonal and
    "clearance" the distance to the nearest obstacle or wall:

    * ``"centre"``: free iff the cell centre has clearance > radius + margin.
    * ``"under"`` (conservative): free iff the centre has clearance > radius + margin + h, so
      every point of the cell is collision-free. Any 8-connected path through free cells,
      drawn between cell centres, is collision-free with the given margin.
    * ``"over"`` (optimistic): free iff the centre has clearance > radius + margin - h, so
      every cell that contains any collision-free point is free. If no grid path exists, no
      continuous path exists either (monotone if the path is).

    Args:
        scene: The scene (its obstacles are the ones that count).
        cell_m: Cell size [m], any finite size > 0 (see :func:`grid_shape`).
        margin_m: Extra clearance beyond the robot radius [m] (may be negative).
        approx: ``"centre"``, ``"under"`` or ``"over"``, as above.

    Raises:
        ValueError: for a bad cell size or ``approx``.
    """
    rows, cols = grid_shape(scene, cell_m)
    if approx not in APPROX_VALUES:
        raise ValueError(f"approx must be one of {APPROX_VALUES}, got {approx!r}")
    half_diag = cell_m / _SQRT2
    grow = margin_m + {"centre": 0.0, "under": half_diag, "over": -half_diag}[approx]
    region = inflated_obstacles(scene, grow)
    shapely.prepare(region)
    xs = (np.arange(cols) + 0.5) * cell_m
    ys = (np.arange(rows) + 0.5) * cell_m
    gx, gy = np.meshgrid(xs, ys)
    blocked = shapely.intersects_xy(region, gx, gy)
    return np.asarray(~blocked, dtype=bool)


@functools.lru_cache(maxsize=32)
def cached_free_grid(
    scene: Scene, cell_m: float = DEFAULT_CELL_M, margin_m: float = 0.0, approx: Approx = "centre"
) -> BoolGrid:
    """:func:`free_grid`, cached per arguments and read-only."""
    grid = free_grid(scene, cell_m, margin_m, approx)
    grid.flags.writeable = False
    return grid
