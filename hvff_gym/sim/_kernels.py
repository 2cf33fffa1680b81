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
    """
    m = p.shape[0]
    for k in range(ray_angles_rad.shape[0]):
        a = heading_rad + ray_angles_rad[k]
        dx = math.cos(a)
        dy = math.sin(a)
        best = max_range_m
        for s in range(m):
            ex = e[s, 0]
            ey = e[s, 1]
            denom = dx * ey - dy * ex
            if denom == 0.0:
                continue  # parallel: a collinear graze is caught by the neighbouring edges
            wx = p[s, 0] - ox
            wy = p[s, 1] - oy
            t = (wx * ey - wy * ex) / denom
            if t < 0.0 or t >= best:
                continue
            u = (wx * dy - wy * dx) / denom
            if 0.0 <= u <= 1.0:
                best = t
        out[k] = best


@njit(cache=True)
def min_distance(
    x: float, y: float, p: np.ndarray, e: np.ndarray
) -> float:  # pragma: no cover - compiled
    """Distance from ``(x, y)`` to the nearest of the segments ``p + u e`` (inf if none)."""
    best2 = math.inf
    for s in range(p.shape[0]):
        ex = e[s, 0]
        ey = e[s, 1]
        wx = x - p[s, 0]
        wy = y - p[s, 1]
        ee = ex * ex + ey * ey
        u = (wx * ex + wy * ey) / ee if ee > 0.0 else 0.0
        u = min(max(u, 0.0), 1.0)
        qx = wx - u * ex
        qy = wy - u * ey
        d2 = qx * qx + qy * qy
        if d2 < best2:
            best2 = d2
    return math.sqrt(best2)
