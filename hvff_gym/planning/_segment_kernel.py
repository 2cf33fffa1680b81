"""The compiled segment test (numba, ``cache=True``) behind :class:`SegmentIndex`.

Imported only when a visibility graph tests its edges, never by ``import hvff_gym``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

CLEAR, BLOCKED, UNSURE = 0, 1, 2
"""What :func:`classify` says of a segment: it misses every boundary segment, it crosses
one, or it comes within float noise of one (the caller asks GEOS)."""


@njit(cache=True)
def classify(
    ends: np.ndarray,
    seg: np.ndarray,
    cell_start: np.ndarray,
    cell_items: np.ndarray,
    origin_x: float,
    origin_y: float,
    cell_m: float,
    cols: int,
    rows: int,
    scale_m: float,
) -> np.ndarray:  # pragma: no cover - compiled
    """Classify each query segment ``ends[k] = (px, py, qx, qy)`` against the boundary
    segments ``seg`` ``(M, 4)``, bucketed in a uniform grid (CSR: ``cell_items[
    cell_start[c]:cell_start[c + 1]]`` are the boundary segments whose box meets cell ``c``).

    Orientation signs are trusted only beyond a bound on their float error, so CLEAR and
    BLOCKED are exact; anything nearer is UNSURE.
    """
    out = np.zeros(ends.shape[0], dtype=np.int8)
    pad = 1e-9 * cell_m
    for k in range(ends.shape[0]):
        px, py, qx, qy = ends[k, 0], ends[k, 1], ends[k, 2], ends[k, 3]
        dx, dy = qx - px, qy - py
        d1 = abs(dx) + abs(dy)
        verdict = CLEAR
        y_lo, y_hi = min(py, qy), max(py, qy)
        r0 = max(int(np.floor((y_lo - pad - origin_y) / cell_m)), 0)
        r1 = min(int(np.floor((y_hi + pad - origin_y) / cell_m)), rows - 1)
        for r in range(r0, r1 + 1):
            if verdict == BLOCKED:
                break
            band_lo = origin_y + r * cell_m - pad
            band_hi = band_lo + cell_m + 2.0 * pad
            # The query's x range within this row band (the whole of it if horizontal).
            if abs(dy) > 0.0:
                t0 = (band_lo - py) / dy
                t1 = (band_hi - py) / dy
                if t0 > t1:
                    t0, t1 = t1, t0
                t0 = max(t0, 0.0)
                t1 = min(t1, 1.0)
                xa = px + t0 * dx
                xb = px + t1 * dx
            else:
                xa, xb = px, qx
            x_lo, x_hi = min(xa, xb) - pad, max(xa, xb) + pad
            c0 = max(int(np.floor((x_lo - origin_x) / cell_m)), 0)
            c1 = min(int(np.floor((x_hi - origin_x) / cell_m)), cols - 1)
            for c in range(c0, c1 + 1):
                cell = r * cols + c
                for i in range(cell_start[cell], cell_start[cell + 1]):
                    s = cell_items[i]
                    ax, ay, bx, by = seg[s, 0], seg[s, 1], seg[s, 2], seg[s, 3]
                    span = max(max(abs(ax - px), abs(ay - py)), max(abs(bx - px), abs(by - py)))
                    tol1 = d1 * (1e-9 * span + 1e-12 * scale_m)
                    o1 = dx * (ay - py) - dy * (ax - px)
                    o2 = dx * (by - py) - dy * (bx - px)
                    if (o1 > tol1 and o2 > tol1) or (o1 < -tol1 and o2 < -tol1):
                        continue
                    ex, ey = bx - ax, by - ay
                    d2 = abs(ex) + abs(ey)
                    span2 = max(max(abs(px - ax), abs(py - ay)), max(abs(qx - ax), abs(qy - ay)))
                    tol2 = d2 * (1e-9 * span2 + 1e-12 * scale_m)
                    o3 = ex * (py - ay) - ey * (px - ax)
                    o4 = ex * (qy - ay) - ey * (qx - ax)
                    if (o3 > tol2 and o4 > tol2) or (o3 < -tol2 and o4 < -tol2):
                        continue
                    if abs(o1) > tol1 and abs(o2) > tol1 and abs(o3) > tol2 and abs(o4) > tol2:
                        verdict = BLOCKED
                        break
                    verdict = UNSURE
                if verdict == BLOCKED:
                    break
        out[k] = verdict
    return out
