"""The one tracer: grid cells to simple polygons without holes (shapely), conservatively."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import Polygon, box
from shapely.ops import unary_union

from hvff_gym.workspace.importers.raster import trace


def _union(polys: list[tuple[tuple[float, float], ...]]) -> Polygon:
    return unary_union([Polygon(p) for p in polys])


def test_a_row_of_cells_is_one_rectangle_at_the_origin_and_scale() -> None:
    grid = np.zeros((3, 5), dtype=bool)
    grid[1, 1:4] = True
    (poly,) = trace(grid, 0.5, origin_xy=(10.0, 20.0))
    assert len(poly) == 4  # collinear cell corners dropped
    assert Polygon(poly).equals(box(10.5, 20.5, 12.0, 21.0))


def test_a_closed_ring_of_walls_is_cut_into_pieces_without_holes() -> None:
    grid = np.ones((6, 6), dtype=bool)
    grid[1:5, 1:5] = False  # a room: one polygon with a hole, which the format cannot hold
    polys = trace(grid, 1.0)
    assert len(polys) >= 2
    assert all(Polygon(p).is_valid and not Polygon(p).interiors for p in polys)
    # The pieces cover exactly the walls: 36 - 16 cells.
    assert _union(polys).area == pytest.approx(20.0)
    assert (
        _union(polys).symmetric_difference(box(0, 0, 6, 6).difference(box(1, 1, 5, 5))).area < 1e-9
    )


def test_cells_meeting_at_a_corner_give_simple_polygons() -> None:
    grid = np.array([[1, 0, 1], [0, 1, 0], [1, 0, 1]], dtype=bool)
    polys = trace(grid, 0.15)
    assert len(polys) == 5
    assert all(Polygon(p).is_valid for p in polys)


def test_simplification_is_conservative_and_within_its_tolerance() -> None:
    # A staircase diagonal: simplified, it keeps every cell inside and grows by <= tolerance.
    n = 20
    grid = np.tril(np.ones((n, n), dtype=bool))
    exact = _union(trace(grid, 0.05))
    simplified = trace(grid, 0.05, tolerance_m=0.1)
    outline = _union(simplified)
    assert sum(len(p) for p in simplified) < sum(len(p) for p in trace(grid, 0.05)) / 4
    assert outline.buffer(1e-9).contains(exact)  # no occupied cell left out
    assert exact.buffer(0.1 + 1e-9).contains(outline)  # nothing beyond the tolerance
    assert box(0, 0, n * 0.05, n * 0.05).buffer(1e-9).contains(outline)  # clipped to the grid


def test_same_grid_same_polygons_and_empty_grid_none() -> None:
    rng = np.random.default_rng(3)
    grid = rng.random((30, 40)) < 0.3
    assert trace(grid, 0.1) == trace(grid.copy(), 0.1)
    assert _union(trace(grid, 0.1)).area == pytest.approx(grid.sum() * 0.01)
    assert trace(np.zeros((4, 4), dtype=bool), 1.0) == []
    with pytest.raises(ValueError, match="cell_m must be > 0"):
        trace(grid, 0.0)
