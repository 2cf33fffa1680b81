"""Compiled inner loops of the range sensor (numba, ``cache=True``).

The sensor is the env's hot path: 24 rays against the segments near the robot at every
step. In numpy the ~20 small array operations cost 40-80 us per cast on the development
machine; these loops cost about 1 us. Importing this module imports numba (about 0.3 s), so
it is imported only when a :class:`~hvff_gym.sim.world.World` is built, never by
``import hvff_gym``. No ``fastmath``: results are bitwise reproducible.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def cast_rays(
    ox: float,
    oy: float,
    heading_rad: float,
    ray_angles_rad: np.ndarray,
    p: np.ndarray,
    e: np.ndarray,
    max_range_m: float,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Write into ``out[k]`` the distance along ray k to the first of the segments ``p + u e``.

    Ray k starts at ``(ox, oy)`` with world angle ``heading_rad + ray_angles_rad[k]``;
    ``p`` and ``e`` are ``(M, 2)`` segment starts and edge vectors. Misses read max range.

    Segments outside, rays inside: what does not depend on the ray (the offset ``w`` from
    the origin to the segment's start and ``t``'s numerator) is computed once per segment.
    Each ray still meets the segments in order with the same operations on the same
    values, so ``out`` is bitwise what the ray-by-ray loop gave (``tests/sim/test_sensor.py``).
    """
    m = p.shape[0]
    n = ray_angles_rad.shape[0]
    dxs = np.empty(n)
    dys = np.empty(n)
    for k in range(n):
        a = heading_rad + ray_angles_rad[k]
        dxs[k] = math.cos(a)
        dys[k] = math.sin(a)
        out[k] = max_range_m
    for s in range(m):
        ex = e[s, 0]
        ey = e[s, 1]
        wx = p[s, 0] - ox
        wy = p[s, 1] - oy
        num_t = wx * ey - wy * ex
        for k in range(n):
            dx = dxs[k]
            dy = dys[k]
            denom = dx * ey - dy * ex
            if denom == 0.0:
                continue  # parallel: a collinear graze is caught by the neighbouring edges
            t = num_t / denom
            if t < 0.0 or t >= out[k]:
                continue
            u = (wx * dy - wy * dx) / denom
            if 0.0 <= u <= 1.0:
                out[k] = t


@njit(cache=True)
def min_distance(
    x: float, y: float, p: np.ndarray, e: np.ndarray
) -> float:  # pragma: no cover - compiled
    """Distance from ``(x, y)`` to the nearest of the segments ``p + u e`` (inf if none)."""
    best2 = math.inf
    for s in range(p.shape[0]):
        d2 = offset_segment_d2(x - p[s, 0], y - p[s, 1], e[s, 0], e[s, 1])
        if d2 < best2:
            best2 = d2
    return math.sqrt(best2)


@njit(cache=True)
def offset_segment_d2(wx: float, wy: float, ex: float, ey: float) -> float:  # pragma: no cover
    """Squared distance from the point ``w`` to the segment ``u e``, ``0 <= u <= 1`` (both
    relative to the segment's start)."""
    ee = ex * ex + ey * ey
    u = (wx * ex + wy * ey) / ee if ee > 0.0 else 0.0
    u = min(max(u, 0.0), 1.0)
    qx = wx - u * ex
    qy = wy - u * ey
    return qx * qx + qy * qy


@njit(cache=True)
def _bucket_pass(
    segments: np.ndarray,
    cell: float,
    nx: int,
    ny: int,
    reach: float,
    counts: np.ndarray,
    out: np.ndarray,
    fill: bool,
) -> None:  # pragma: no cover - compiled
    """Visit every (cell, segment) pair with the segment within ``reach`` of the cell centre:
    count it in ``counts[cell]`` or, with ``fill``, write the segment at ``out[counts[cell]]``
    and advance ``counts[cell]``.

    The test is ``sensor.segment_point_distances(...) <= reach`` operation for operation,
    over the same bounding box of cells; only cells of a column that cannot be within reach
    (farther than ``reach`` plus one cell from the segment's stretch across the column) are
    skipped, so that a long segment costs its length, not its bounding box.
    """
    margin = reach + cell
    for k in range(segments.shape[0]):
        x0 = segments[k, 0]
        y0 = segments[k, 1]
        x1 = segments[k, 2]
        y1 = segments[k, 3]
        i0 = max(0, math.floor((min(x0, x1) - reach) / cell - 0.5))
        i1 = min(nx - 1, math.ceil((max(x0, x1) + reach) / cell - 0.5))
        j0 = max(0, math.floor((min(y0, y1) - reach) / cell - 0.5))
        j1 = min(ny - 1, math.ceil((max(y0, y1) + reach) / cell - 0.5))
        ex = x1 - x0
        ey = y1 - y0
        ee = ex * ex + ey * ey
        safe = ee if ee > 0.0 else 1.0
        for i in range(i0, i1 + 1):
            cx = (i + 0.5) * cell
            # The stretch t in [lo, hi] of the segment within `margin` of the column in x.
            lo, hi = 0.0, 1.0
            if ex != 0.0:
                ta = (cx - margin - x0) / ex
                tb = (cx + margin - x0) / ex
                lo = max(lo, min(ta, tb))
                hi = min(hi, max(ta, tb))
                if lo > hi:
                    continue
            elif abs(x0 - cx) > margin:
                continue
            ya = y0 + lo * ey
            yb = y0 + hi * ey
            ja = max(j0, math.floor((min(ya, yb) - margin) / cell - 0.5))
            jb = min(j1, math.ceil((max(ya, yb) + margin) / cell - 0.5))
            wx = cx - x0
            for j in range(ja, jb + 1):
                wy = (j + 0.5) * cell - y0
                u = (wx * ex + wy * ey) / safe
                u = min(max(u, 0.0), 1.0)
                dx = wx - u * ex
                dy = wy - u * ey
                if math.sqrt(dx * dx + dy * dy) <= reach:
                    c = i * ny + j
                    if fill:
                        out[counts[c]] = k
                    counts[c] += 1


@njit(cache=True)
def bucket_segments(
    segments: np.ndarray, cell: float, nx: int, ny: int, reach: float
) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """The bucket grid of ``segments`` ``(M, 4)``: ``(offsets, order)``.

    Cell ``c = i * ny + j`` (centre ``((i + 0.5) cell, (j + 0.5) cell)``) holds the segments
    ``order[offsets[c]:offsets[c + 1]]``, ascending: those within ``reach`` of its centre.
    """
    counts = np.zeros(nx * ny, dtype=np.int64)
    none = np.zeros(0, dtype=np.int64)
    _bucket_pass(segments, cell, nx, ny, reach, counts, none, False)
    offsets = np.zeros(nx * ny + 1, dtype=np.int64)
    offsets[1:] = np.cumsum(counts)
    out = np.empty(offsets[-1], dtype=np.int64)
    counts[:] = offsets[:-1]  # now each cell's next free slot
    _bucket_pass(segments, cell, nx, ny, reach, counts, out, True)
    return offsets, out
