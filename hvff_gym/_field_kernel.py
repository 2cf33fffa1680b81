"""Compiled Dijkstra search for :mod:`hvff_gym.distance_field` (numba, ``cache=True``).

A pure-Python Dijkstra over a 200 x 200 grid costs about half a second; compiled, a few
milliseconds, which matters for ``HVFF-Random-v0`` where every reset draws a new workspace.
Imported only when a geodesic distance field is built, never by ``import hvff_gym``.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from numba import njit


@njit(cache=True)
def dijkstra_8(free: np.ndarray, source_row: int, source_col: int,
               source_cost: float) -> np.ndarray:  # pragma: no cover - compiled
    """Octile path length [cells] from the source cell to every cell of ``free``.

    ``free`` is a ``(rows, cols)`` bool grid; moves go to the 8 neighbours (diagonal cost
    sqrt 2), only between free cells. Blocked and unreachable cells read inf.
    """
    rows, cols = free.shape
    cost = np.full((rows, cols), np.inf)
    if not free[source_row, source_col]:
        return cost
    cost[source_row, source_col] = source_cost
    heap = [(source_cost, source_row, source_col)]
    diag = math.sqrt(2.0)
    while len(heap) > 0:
        d, r, c = heapq.heappop(heap)
        if d > cost[r, c]:
            continue
        for dr in range(-1, 2):
            rr = r + dr
            if rr < 0 or rr >= rows:
                continue
            for dc in range(-1, 2):
                if dr == 0 and dc == 0:
                    continue
                cc = c + dc
                if cc < 0 or cc >= cols or not free[rr, cc]:
                    continue
                nd = d + (diag if dr != 0 and dc != 0 else 1.0)
                if nd < cost[rr, cc]:
                    cost[rr, cc] = nd
                    heapq.heappush(heap, (nd, rr, cc))
    return cost
