"""Which segments between clear points meet a polygonal region: a uniform grid of its
boundary and a compiled test, GEOS only where float noise could decide.

A visibility graph asks whether the segment between two nodes meets the obstacles grown by
the robot radius (:attr:`~hvff_gym.planning.visibility.FreeSpace.blocked`). Both end points
lie outside that region (every node keeps at least the radius from everything), so the
segment meets it exactly when it meets its boundary. :class:`SegmentIndex` buckets the
boundary's segments in a uniform grid and tests only those in the cells the query passes
(:mod:`hvff_gym.planning._segment_kernel`, about a microsecond a query against tens for
``shapely.intersects`` on the prepared region). An orientation is trusted only when it
exceeds a bound on its float error, so "clear" and "crossed" are exact; a query within that
bound of a boundary segment (touching it, grazing a vertex) goes to ``shapely.intersects``,
so the answers are shapely's, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry.base import BaseGeometry


class SegmentIndex:
    """The boundary of ``region`` within the box ``[0, W] x [0, H]``, bucketed for segment
    queries whose end points lie in the box and outside ``region``.

    Args:
        region: The (prepared) region, e.g. ``FreeSpace.blocked``.
        size_m: The box ``(W, H)`` [m] the queries stay in.
    """

    def __init__(self, region: BaseGeometry, size_m: tuple[float, float]) -> None:
        self.region = region
        w, h = float(size_m[0]), float(size_m[1])
        rings = shapely.get_rings(shapely.get_parts(region))
        coords, ring = shapely.get_coordinates(rings, return_index=True)
        same = ring[1:] == ring[:-1]
        seg = np.concatenate((coords[:-1][same], coords[1:][same]), axis=1)
        pad = 1e-6 * max(w, h, 1.0)
        lo_x = np.minimum(seg[:, 0], seg[:, 2])
        hi_x = np.maximum(seg[:, 0], seg[:, 2])
        lo_y = np.minimum(seg[:, 1], seg[:, 3])
        hi_y = np.maximum(seg[:, 1], seg[:, 3])
        inside = (hi_x >= -pad) & (lo_x <= w + pad) & (hi_y >= -pad) & (lo_y <= h + pad)
        self.segments = np.ascontiguousarray(seg[inside], dtype=np.float64)
        lo_x, hi_x, lo_y, hi_y = lo_x[inside], hi_x[inside], lo_y[inside], hi_y[inside]
        m = len(self.segments)
        # About two boundary segments a cell, at most 512 x 512 cells.
        cells_per_side = int(min(512, max(1, math.ceil(math.sqrt(max(m, 1) / 2.0)))))
        self.origin = (-2.0 * pad, -2.0 * pad)
        self.cell_m = (max(w, h) + 4.0 * pad) / cells_per_side
        self.cols = math.ceil((w + 4.0 * pad) / self.cell_m)
        self.rows = math.ceil((h + 4.0 * pad) / self.cell_m)
        eps = 1e-9 * self.cell_m
        c0 = np.clip(np.floor((lo_x - eps - self.origin[0]) / self.cell_m), 0, self.cols - 1)
        c1 = np.clip(np.floor((hi_x + eps - self.origin[0]) / self.cell_m), 0, self.cols - 1)
        r0 = np.clip(np.floor((lo_y - eps - self.origin[1]) / self.cell_m), 0, self.rows - 1)
        r1 = np.clip(np.floor((hi_y + eps - self.origin[1]) / self.cell_m), 0, self.rows - 1)
        c0, c1, r0, r1 = (a.astype(np.int64) for a in (c0, c1, r0, r1))
        span_c, span_r = c1 - c0 + 1, r1 - r0 + 1
        counts = span_c * span_r
        owner = np.repeat(np.arange(m), counts)
        k = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
        cell = (r0[owner] + k // span_c[owner]) * self.cols + (c0[owner] + k % span_c[owner])
        order = np.argsort(cell, kind="stable")
        self.cell_items = np.ascontiguousarray(owner[order], dtype=np.int64)
        self.cell_start = np.zeros(self.rows * self.cols + 1, dtype=np.int64)
        np.add.at(self.cell_start, cell + 1, 1)
        self.cell_start = np.cumsum(self.cell_start)
        self.scale_m = float(max(w, h, 1.0))

    def meets(
        self, starts: npt.NDArray[np.float64], ends: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.bool_]:
        """Whether each segment ``starts[k]-ends[k]`` meets the region: exactly
        ``shapely.intersects(region, segment)``, for end points outside the region."""
        from hvff_gym.planning._segment_kernel import UNSURE, classify

        if len(starts) == 0:
            return np.zeros(0, dtype=bool)
        query = np.ascontiguousarray(np.concatenate((starts, ends), axis=1), dtype=np.float64)
        verdict = classify(
            query,
            self.segments,
            self.cell_start,
            self.cell_items,
            self.origin[0],
            self.origin[1],
            self.cell_m,
            self.cols,
            self.rows,
            self.scale_m,
        )
        out = verdict == 1
        unsure = np.flatnonzero(verdict == UNSURE)
        if unsure.size:
            lines = shapely.linestrings(np.stack((starts[unsure], ends[unsure]), axis=1))
            out[unsure] = shapely.intersects(self.region, lines)
        return np.asarray(out, dtype=bool)
