"""The compiled search core (numba, ``cache=True``): one multi-source Dijkstra on a grid.

A pure-Python heap Dijkstra over a 320 x 320 grid costs about 0.13 s; compiled, about
0.02 s. Imported only when a search runs, never by ``import hvff_gym``.
"""

from __future__ import annotations

import heapq

import numpy as np
from numba import njit

SOURCE = -2
"""Parent marker of a source cell (the path ends there)."""

UNREACHED = -1
"""Parent marker of a cell no path reaches."""


@njit(cache=True)
def cost_to_go(
    free: np.ndarray,
    source_flat: np.ndarray,
    source_cost: np.ndarray,
    move_dr: np.ndarray,
    move_dc: np.ndarray,
    move_cost: np.ndarray,
    stop_flat: int,
) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """Least path cost [cells] from every cell to the nearest source, and the next cell.

    Args:
        free: ``(rows, cols)`` bool grid; paths go through free cells only.
        source_flat: Flat indices ``row * cols + col`` of the source cells.
        source_cost: Their starting costs.
        move_dr, move_dc, move_cost: The moves the search expands by (from a cell nearer a
            source to one farther away) and their costs.
        stop_flat: Stop as soon as this flat index is settled (-1: search everything).

    Returns:
        ``(cost, parent)`` as ``(rows, cols)`` arrays: ``cost`` inf where unreached,
        ``parent`` the flat index of the next cell toward a source, :data:`SOURCE` at a
        source, :data:`UNREACHED` elsewhere. The heap orders by ``(cost, flat index)``, so
        ties break the same way as a Python ``heapq`` of ``(cost, index)`` tuples.
    """
    rows, cols = free.shape
    n = rows * cols
    cost = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int64)
    heap = [(0.0, np.int64(0)) for _ in range(0)]
    for k in range(source_flat.shape[0]):
        i = np.int64(source_flat[k])
        cost[i] = source_cost[k]
        parent[i] = -2
        heap.append((float(source_cost[k]), i))
    heapq.heapify(heap)
    flat = free.ravel()
    while len(heap) > 0:
        d, i = heapq.heappop(heap)
        if d > cost[i]:
            continue
        if i == stop_flat:
            break
        r = i // cols
        c = i - r * cols
        for m in range(move_dr.shape[0]):
            rr = r + move_dr[m]
            cc = c + move_dc[m]
            if rr < 0 or rr >= rows or cc < 0 or cc >= cols:
                continue
            j = rr * cols + cc
            if not flat[j]:
                continue
            nd = d + move_cost[m]
            if nd < cost[j]:
                cost[j] = nd
                parent[j] = i
                heapq.heappush(heap, (nd, j))
    return cost.reshape(rows, cols), parent.reshape(rows, cols)
