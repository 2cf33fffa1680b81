"""Compiled certainty-grid update of Section 3.1.1 (numba, ``cache=True``): exact beam traversal.

Each beam walks the cells it crosses with Amanatides and Woo's voxel traversal (1987), so
every cell the beam passes through, however short the chord, is visited once. About 10 us
for 24 beams of 4 m in 0.1 m cells, against about 100 us for the sampled numpy version it
replaced. No ``fastmath``: bitwise reproducible.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def update_grid(
    values: np.ndarray,
    hit_stamp: np.ndarray,
    cross_stamp: np.ndarray,
    step: int,
    ox: float,
    oy: float,
    ends: np.ndarray,
    hit: np.ndarray,
    max_beam_m: float,
    cell_m: float,
    increment: int,
    decrement: int,
    max_value: int,
) -> None:  # pragma: no cover - compiled
    """One scan: hit cells gain ``increment`` (capped), crossed cells lose ``decrement``.

    A beam longer than ``max_beam_m`` is traversed only that far (its hit cell still counts).
    A cell changes at most once per scan and a cell both hit and crossed counts as hit;
    ``step`` is a fresh stamp for this scan (the stamps replace per-scan clearing). A beam's
    own end cell is crossed when it did not hit. Hit points outside the grid count in the
    nearest border cell; crossed cells outside the grid are skipped.
    """
    rows, cols = values.shape
    inv = 1.0 / cell_m
    n = ends.shape[0]
    # Pass 1: stamp the hit cells, so that crossings do not erase what a beam just saw.
    for k in range(n):
        if hit[k]:
            c = min(max(math.floor(ends[k, 0] * inv), 0), cols - 1)
            r = min(max(math.floor(ends[k, 1] * inv), 0), rows - 1)
            hit_stamp[r, c] = step
    # Pass 2: walk every beam from the origin's cell to its end cell.
    c0 = math.floor(ox * inv)
    r0 = math.floor(oy * inv)
    for k in range(n):
        ex = ends[k, 0]
        ey = ends[k, 1]
        length = math.hypot(ex - ox, ey - oy)
        clipped = length > max_beam_m
        if clipped:
            ex = ox + (ex - ox) * (max_beam_m / length)
            ey = oy + (ey - oy) * (max_beam_m / length)
        c1 = math.floor(ex * inv)
        r1 = math.floor(ey * inv)
        dx = ex - ox
        dy = ey - oy
        step_c = 1 if dx > 0.0 else -1
        step_r = 1 if dy > 0.0 else -1
        # Parametric distance (t in [0, 1] along the beam) to the next vertical/horizontal
        # cell boundary, and between boundaries.
        if dx != 0.0:
            next_x = (c0 + (1 if dx > 0.0 else 0)) * cell_m
            t_max_x = (next_x - ox) / dx
            t_delta_x = cell_m / abs(dx)
        else:
            t_max_x = math.inf
            t_delta_x = math.inf
        if dy != 0.0:
            next_y = (r0 + (1 if dy > 0.0 else 0)) * cell_m
            t_max_y = (next_y - oy) / dy
            t_delta_y = cell_m / abs(dy)
        else:
            t_max_y = math.inf
            t_delta_y = math.inf
        c = c0
        r = r0
        remaining = abs(c1 - c0) + abs(r1 - r0)
        while True:
            is_end = remaining == 0
            if is_end and hit[k] and not clipped:
                break  # the hit cell gains below, it is not crossed
            if (
                0 <= r < rows
                and 0 <= c < cols
                and hit_stamp[r, c] != step
                and cross_stamp[r, c] != step
            ):
                cross_stamp[r, c] = step
                values[r, c] = max(values[r, c] - decrement, 0)
            if is_end:
                break
            if t_max_x < t_max_y:
                c += step_c
                t_max_x += t_delta_x
            else:
                r += step_r
                t_max_y += t_delta_y
            remaining -= 1
    # Pass 3: each hit cell gains once.
    for k in range(n):
        if hit[k]:
            c = min(max(math.floor(ends[k, 0] * inv), 0), cols - 1)
            r = min(max(math.floor(ends[k, 1] * inv), 0), rows - 1)
            if hit_stamp[r, c] == step:
                values[r, c] = min(values[r, c] + increment, max_value)
                hit_stamp[r, c] = -step  # applied: later beams into this cell add nothing
