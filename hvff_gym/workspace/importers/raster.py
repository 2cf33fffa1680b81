"""Occupancy grids to obstacle polygons: the one tracer of every importer.

The occupied cells of a grid become polygons through shapely (GEOS), not a hand-written
contour tracer: each row's runs of occupied cells are boxes, their union
(``shapely.unary_union``) is the traced outline, exact on the cell boundaries. Three steps
then make it a valid ``hvff-workspace/1`` obstacle list:

- **simplification** within ``tolerance_m``, conservatively: the outline is first grown by
  ``tolerance_m / 2`` (mitred corners), then Douglas-Peucker-simplified by ``tolerance_m / 2``
  (``shapely.simplify``, topology preserved). Since a simplified line stays within its
  tolerance of the original, every occupied cell stays inside an obstacle, and no obstacle
  reaches more than ``tolerance_m`` beyond its cells: a passage can only get narrower, by at
  most ``2 * tolerance_m``, never wider. ``tolerance_m = 0`` keeps the cells' outline exactly
  (collinear vertices dropped);
- **holes** (a closed ring of walls is a polygon with a hole, which the format cannot hold)
  are cut away: the polygon is split by a vertical line through a hole, and the halves again,
  until no piece has one;
- pieces that touch themselves at a vertex (two cells meeting at a corner close a ring) are
  split the same way, so that every obstacle is a simple polygon.

Grids are indexed ``[row, column]`` with row 0 at the *bottom* (y up), as the workspace is.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon, box
from shapely.geometry.base import BaseGeometry

Vertices = tuple[tuple[float, float], ...]

_MIN_AREA = 1e-9
"""Pieces smaller than this [cell units squared] are cut-off rounding error, dropped."""

_MAX_SPLIT_DEPTH = 64
"""Bound on the recursive cuts of one polygon (each cut removes a hole or a self-touch)."""


def run_boxes(occupied: np.ndarray) -> np.ndarray:
    """The horizontal runs of occupied cells as shapely boxes (one per run), in cell units
    (cell ``[r, c]`` is ``[c, c + 1] x [r, r + 1]``): integers, exact in floating point, so
    that the union and the cuts never leave slivers of rounding error.

    Args:
        occupied: ``(rows, cols)`` booleans, row 0 at the bottom.
    """
    grid = np.asarray(occupied, dtype=bool)
    padded = np.zeros((grid.shape[0], grid.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = grid
    edges = np.diff(padded, axis=1)
    rows, starts = np.nonzero(edges == 1)
    _, ends = np.nonzero(edges == -1)  # row-major order: ends pair with starts
    return shapely.box(starts, rows, ends, rows + 1)


def trace(
    occupied: np.ndarray,
    cell_m: float,
    origin_xy: tuple[float, float] = (0.0, 0.0),
    tolerance_m: float = 0.0,
    clip_to_grid: bool = True,
) -> list[Vertices]:
    """The occupied cells of ``occupied`` as simple polygons without holes.

    Args:
        occupied: ``(rows, cols)`` booleans, row 0 at the bottom.
        cell_m: Cell side [m], > 0.
        origin_xy: Position of the grid's lower-left corner [m].
        tolerance_m: Simplification tolerance [m], >= 0 (see the module docstring).
        clip_to_grid: Cut off what the tolerance grew beyond the grid's extent (the extent
            becomes the workspace's walled field).

    Returns:
        Each polygon's vertices, counter-clockwise, not closed; ordered by their lowest,
        then leftmost, vertex, so that the same grid always gives the same list.
    """
    if cell_m <= 0 or tolerance_m < 0:
        raise ValueError(
            f"trace: cell_m must be > 0 and tolerance_m >= 0, got {cell_m}, {tolerance_m}"
        )
    boxes = run_boxes(occupied)
    rows, cols = np.shape(occupied)
    clip = (0.0, 0.0, float(cols), float(rows)) if clip_to_grid else None
    return simple_polygons(list(boxes), tolerance_m / cell_m, clip, cell_m, origin_xy)


def simple_polygons(
    shapes: list[BaseGeometry],
    tolerance: float = 0.0,
    clip: tuple[float, float, float, float] | None = None,
    cell_m: float = 1.0,
    origin_xy: tuple[float, float] = (0.0, 0.0),
) -> list[Vertices]:
    """The union of ``shapes`` as simple polygons without holes (see the module docstring).

    Args:
        shapes: Polygons in cell units (run boxes, a cylinder's polygon), overlapping or not.
        tolerance: Simplification tolerance in cell units, >= 0.
        clip: ``(xmin, ymin, xmax, ymax)`` in cell units to cut the result to, or None.
        cell_m, origin_xy: The output is ``origin_xy + cell_m * (x, y)`` [m], rounded to
            1e-9 m.

    Returns:
        Each polygon's vertices, counter-clockwise, not closed; ordered by their lowest,
        then leftmost, vertex, so that the same input always gives the same list.
    """
    if not shapes:
        return []
    outline: BaseGeometry = shapely.unary_union(shapes)
    if tolerance > 0:
        outline = outline.buffer(tolerance / 2, join_style="mitre").simplify(
            tolerance / 2, preserve_topology=True
        )
    else:
        outline = outline.simplify(0.0)
    if clip is not None:
        outline = outline.intersection(box(*clip))
    pieces: list[Polygon] = []
    for poly in _polygons(outline):
        pieces.extend(_simple_pieces(poly, 0))
    out = [_vertices(p, cell_m, origin_xy) for p in pieces if p.area > _MIN_AREA]
    return sorted(out, key=lambda v: min((y, x) for x, y in v))


def _polygons(geom: BaseGeometry) -> list[Polygon]:
    if isinstance(geom, Polygon):
        return [geom] if not geom.is_empty and geom.area > 0 else []
    if isinstance(geom, MultiPolygon) or hasattr(geom, "geoms"):
        return [p for g in geom.geoms for p in _polygons(g)]
    return []  # lines and points left by a cut


def _is_simple(poly: Polygon) -> bool:
    return not poly.interiors and Polygon(poly.exterior.coords).is_valid


def _simple_pieces(poly: Polygon, depth: int) -> list[Polygon]:
    """``poly`` cut by vertical lines until every piece is simple and has no hole."""
    poly = poly.simplify(0.0)  # a cut leaves collinear vertices on the cut line
    if _is_simple(poly):
        return [poly]
    if depth >= _MAX_SPLIT_DEPTH:
        raise ValueError("trace: could not cut a traced polygon into simple pieces")
    minx, miny, maxx, maxy = poly.bounds
    if poly.interiors:
        # The middle of the hole's x-range: a half-integer for cells, exact.
        hx0, _, hx1, _ = poly.interiors[0].bounds
        cut_x = 0.5 * (hx0 + hx1)
    else:  # touches itself: cut at its self-touching vertex's x, nudged off the vertex
        coords = list(poly.exterior.coords)[:-1]
        seen: set[tuple[float, float]] = set()
        cut_x = 0.5 * (minx + maxx)
        for c in coords:
            if c in seen:
                cut_x = c[0]
                break
            seen.add(c)
        if cut_x in (minx, maxx):
            cut_x = 0.5 * (minx + maxx)
    left = poly.intersection(box(minx - 1.0, miny - 1.0, cut_x, maxy + 1.0))
    right = poly.intersection(box(cut_x, miny - 1.0, maxx + 1.0, maxy + 1.0))
    out: list[Polygon] = []
    for half in (left, right):
        for piece in _polygons(half):
            out.extend(_simple_pieces(piece, depth + 1))
    return out


def _vertices(poly: Polygon, cell_m: float, origin_xy: tuple[float, float]) -> Vertices:
    ring = shapely.geometry.polygon.orient(poly, sign=1.0).exterior
    x0, y0 = origin_xy
    return tuple(
        (round(x0 + cell_m * float(x), 9), round(y0 + cell_m * float(y), 9))
        for x, y in ring.coords[:-1]
    )
