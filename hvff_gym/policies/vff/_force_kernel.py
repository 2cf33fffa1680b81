"""Compiled parts of VFF's ``act`` (numba, ``cache=True``, no ``fastmath``): bitwise numpy's.

Each kernel does, element by element, the floating-point operations of the numpy
expressions it replaced (``VFFPolicy.act``'s window offsets, the ``"constant"`` repulsion's
weights, ``_free_distance``'s corridor test), in the same order, so the results are bitwise
equal; only the array temporaries and numpy's per-call overhead are gone. The sums that
numpy leaves to BLAS (``weight @ off_x``) stay in numpy: their summation order is BLAS's.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def window_offsets(
    values: np.ndarray,
    row0: int,
    row1: int,
    col0: int,
    col1: int,
    cell_m: float,
    x: float,
    y: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """The occupied cells of ``values[row0:row1, col0:col1]`` as offsets robot -> cell centre.

    Returns:
        ``(off_x, off_y, certainty)`` [m, m, -], in ``np.nonzero``'s (row-major) order:
        ``off_x = (col + (col0 + 0.5)) * cell_m - x`` with ``col`` the window column, and
        the same for ``off_y``; ``certainty`` the cell values as float64.
    """
    count = 0
    for r in range(row0, row1):
        for c in range(col0, col1):
            if values[r, c] != 0:
                count += 1
    off_x = np.empty(count)
    off_y = np.empty(count)
    certainty = np.empty(count)
    cx = col0 + 0.5
    cy = row0 + 0.5
    k = 0
    for r in range(row0, row1):
        for c in range(col0, col1):
            v = values[r, c]
            if v != 0:
                off_x[k] = (float(c - col0) + cx) * cell_m - x
                off_y[k] = (float(r - row0) + cy) * cell_m - y
                certainty[k] = float(v)
                k += 1
    return off_x, off_y, certainty


@njit(cache=True)
def constant_weights(
    off_x: np.ndarray, off_y: np.ndarray, certainty: np.ndarray, min_d: float, gain: float
) -> np.ndarray:  # pragma: no cover - compiled
    """``certainty * (gain / (d * d * d))`` with ``d = max(hypot, min_d)`` (Models 22-25)."""
    n = off_x.shape[0]
    weight = np.empty(n)
    for k in range(n):
        ox = off_x[k]
        oy = off_y[k]
        d = math.sqrt(ox * ox + oy * oy)
        if d < min_d:  # np.maximum's: a NaN stays NaN
            d = min_d
        weight[k] = certainty[k] * (gain / (d * d * d))
    return weight


@njit(cache=True)
def free_travel(
    c: float, s: float, corridor_m: float, off_x: np.ndarray, off_y: np.ndarray
) -> float:  # pragma: no cover - compiled
    """``VFFPolicy._free_distance`` for ``c, s = cos, sin(heading)``: the least
    ``along - sqrt(w^2 - lateral^2)`` over points ahead within the corridor, at least 0;
    ``inf`` when none is."""
    w2 = corridor_m * corridor_m
    best = math.inf
    found = False
    for k in range(off_x.shape[0]):
        ox = off_x[k]
        oy = off_y[k]
        along = c * ox + s * oy
        lateral = c * oy - s * ox
        room = w2 - lateral * lateral
        if along > 0.0 and room > 0.0:
            # Never NaN: along > 0 and 0 < room <= w^2 (a NaN fails both tests).
            reach = along - math.sqrt(room)
            if not found or reach < best:
                best = reach
            found = True
    if not found:
        return math.inf
    return max(best, 0.0)
