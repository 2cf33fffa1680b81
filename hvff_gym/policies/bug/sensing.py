"""What the Bug policies know of the obstacles: the sensed points, and free ranges among them.

Both Bug policies are sensor-based: they never read the a-priori map's obstacles. The
range ring is sparse (24 rays by default, 15 deg apart), so a thin wall's end can fall
between two rays of one scan; :class:`PointMemory` keeps every point a ray has hit, one per
cell of a hash, and the policies reason on the points near the robot, as a denser sensor
would report them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


class PointMemory:
    """The sensed obstacle points, at most one per ``cell_m`` square (the first one hit).

    Args:
        cell_m: Cell side of the hash [m].
    """

    def __init__(self, cell_m: float) -> None:
        self.cell_m = float(cell_m)
        self._cells: dict[tuple[int, int], tuple[float, float]] = {}
        self._array = np.zeros((0, 2))
        self._stale = False

    def clear(self) -> None:
        """Forget every point."""
        self._cells.clear()
        self._array = np.zeros((0, 2))
        self._stale = False

    def __len__(self) -> int:
        """The number of points kept."""
        return len(self._cells)

    def add(self, points: np.ndarray) -> None:
        """Remember the hit points ``(K, 2)`` [m] (a cell keeps the first point it got)."""
        keys = np.floor(np.asarray(points, dtype=np.float64) / self.cell_m).astype(np.int64)
        for (i, j), (px, py) in zip(keys.tolist(), np.asarray(points).tolist(), strict=True):
            if (i, j) not in self._cells:
                self._cells[(i, j)] = (float(px), float(py))
                self._stale = True

    @property
    def points(self) -> np.ndarray:
        """Every point kept, ``(M, 2)`` [m], in the order they were first sensed."""
        if self._stale:
            self._array = np.array(list(self._cells.values()), dtype=np.float64).reshape(-1, 2)
            self._stale = False
        return self._array

    def near(self, x: float, y: float, radius_m: float) -> np.ndarray:
        """The points within ``radius_m`` of ``(x, y)``, ``(M, 2)`` [m]."""
        pts = self.points
        d2 = (pts[:, 0] - x) ** 2 + (pts[:, 1] - y) ** 2
        return pts[d2 <= radius_m * radius_m]


def ring_directions(count: int) -> np.ndarray:
    """``count`` unit vectors ``(count, 2)``, counter-clockwise from +x, evenly spaced."""
    angles = np.arange(count, dtype=np.float64) * (2.0 * math.pi / count)
    return np.stack((np.cos(angles), np.sin(angles)), axis=1)


def free_ranges(
    offsets: np.ndarray, directions: np.ndarray, grown_radius_m: float, cap_m: float
) -> np.ndarray:
    """How far the robot's centre can move along each direction among grown points.

    Every point is grown into a disc of ``grown_radius_m``; the free range along a unit
    direction is the distance to the first disc it enters, capped at ``cap_m``. A disc the
    robot is already inside blocks only the directions that approach its centre, so a robot
    too close to a point can still move away from it.

    Args:
        offsets: Points relative to the robot's centre ``(M, 2)`` [m].
        directions: Unit vectors ``(K, 2)``.
        grown_radius_m: Radius of the grown discs [m] (robot radius plus a margin).
        cap_m: Largest range reported [m] (the sensing horizon).

    Returns:
        Free ranges ``(K,)`` [m], in ``[0, cap_m]``.
    """
    k = directions.shape[0]
    if offsets.shape[0] == 0:
        return np.full(k, cap_m)
    # Products written out: a BLAS matmul here spawns threads that cost more than it saves.
    along = offsets[:, 0:1] * directions[:, 0] + offsets[:, 1:2] * directions[:, 1]  # (M, K)
    lateral2 = (offsets[:, 0] ** 2 + offsets[:, 1] ** 2)[:, None] - along * along
    room = grown_radius_m * grown_radius_m - lateral2
    blocked = (room > 0.0) & (along > 0.0)
    reach = np.where(blocked, along - np.sqrt(np.maximum(room, 0.0)), cap_m)
    return np.clip(reach.min(axis=0), 0.0, cap_m)


def ring_free_ranges(
    offsets: np.ndarray, count: int, grown_radius_m: float, cap_m: float
) -> np.ndarray:
    """:func:`free_ranges` along the ``count`` directions of :func:`ring_directions`.

    The same values, computed only for the directions each disc can block (those within
    ``asin(grown_radius_m / distance)`` of its bearing), which is a few per point instead
    of all of them.

    Args:
        offsets: Points relative to the robot's centre ``(M, 2)`` [m].
        count: Number of ring directions.
        grown_radius_m: Radius of the grown discs [m].
        cap_m: Largest range reported [m].

    Returns:
        Free ranges ``(count,)`` [m], in ``[0, cap_m]``.
    """
    out = np.full(count, float(cap_m))
    if offsets.shape[0] == 0:
        return out
    step = 2.0 * math.pi / count
    dist = np.hypot(offsets[:, 0], offsets[:, 1])
    bearing = np.arctan2(offsets[:, 1], offsets[:, 0])
    # A disc the robot is inside blocks the half-plane toward its centre.
    half = np.where(
        dist > grown_radius_m,
        np.arcsin(np.minimum(grown_radius_m / np.maximum(dist, 1e-12), 1.0)),
        0.5 * math.pi,
    )
    first = np.ceil((bearing - half) / step).astype(np.int64)
    last = np.floor((bearing + half) / step).astype(np.int64)
    span = np.maximum(last - first + 1, 0)
    point = np.repeat(np.arange(offsets.shape[0]), span)
    k = first[point] + (np.arange(point.shape[0]) - np.repeat(np.cumsum(span) - span, span))
    angle = k * step
    ux, uy = np.cos(angle), np.sin(angle)
    along = offsets[point, 0] * ux + offsets[point, 1] * uy
    room = grown_radius_m * grown_radius_m - (dist[point] ** 2 - along * along)
    ok = (room > 0.0) & (along > 0.0)
    reach = np.clip(along[ok] - np.sqrt(room[ok]), 0.0, cap_m)
    np.minimum.at(out, k[ok] % count, reach)
    return out


def free_travel(offsets: np.ndarray, direction: tuple[float, float], half_width_m: float) -> float:
    """Free travel of a corridor ``half_width_m`` wide each side along ``direction`` [m].

    The distance the robot's centre moves before a disc of ``half_width_m`` around it
    touches a point (the rim's travel when ``half_width_m`` is the radius); ``inf`` if no
    point lies in the corridor ahead.

    Args:
        offsets: Points relative to the robot's centre ``(M, 2)`` [m].
        direction: Unit vector.
        half_width_m: Corridor half-width [m].
    """
    if offsets.shape[0] == 0:
        return math.inf
    ranges = free_ranges(offsets, np.array([direction], dtype=np.float64), half_width_m, math.inf)
    return float(ranges[0])


def blocking_point(
    offsets: np.ndarray, direction: tuple[float, float], grown_radius_m: float, cap_m: float
) -> int:
    """The point whose grown disc the robot meets first along ``direction``, or -1.

    Args:
        offsets: Points relative to the robot's centre ``(M, 2)`` [m].
        direction: Unit vector.
        grown_radius_m: Radius of the grown discs [m].
        cap_m: Only discs met within this distance count [m].

    Returns:
        The index into ``offsets``, -1 if no disc is met within ``cap_m``.
    """
    if offsets.shape[0] == 0:
        return -1
    along = offsets[:, 0] * direction[0] + offsets[:, 1] * direction[1]
    room = grown_radius_m * grown_radius_m - (offsets[:, 0] ** 2 + offsets[:, 1] ** 2 - along**2)
    reach = np.where((room > 0.0) & (along > 0.0), along - np.sqrt(np.maximum(room, 0.0)), np.inf)
    i = int(np.argmin(reach))
    return i if reach[i] <= cap_m else -1


def connected(points: np.ndarray, seed: int, link_m: float) -> np.ndarray:
    """The points linked to ``points[seed]`` by chains of steps shorter than ``link_m``.

    With ``link_m`` twice the grown radius these are one obstacle of the C-space: the
    robot cannot pass between two points closer than that. A compiled breadth-first search
    (the squared distances ``dx * dx + dy * dy < link_m ** 2`` as numpy computes them, so
    the set is the one of the pairwise-distance matrix, without building it).

    Args:
        points: Points ``(M, 2)`` [m].
        seed: Index of the start point.
        link_m: Longest link [m].

    Returns:
        A boolean mask ``(M,)``.
    """
    pts = np.ascontiguousarray(points, dtype=np.float64)
    return _connected(pts, int(seed), float(link_m) * float(link_m))


@njit(cache=True)
def _connected(points: np.ndarray, seed: int, link2: float) -> np.ndarray:  # pragma: no cover
    m = points.shape[0]
    mask = np.zeros(m, dtype=np.bool_)
    queue = np.empty(m, dtype=np.int64)
    mask[seed] = True
    queue[0] = seed
    head, tail = 0, 1
    while head < tail:
        i = queue[head]
        head += 1
        x = points[i, 0]
        y = points[i, 1]
        for j in range(m):
            if not mask[j]:
                dx = x - points[j, 0]
                dy = y - points[j, 1]
                if dx * dx + dy * dy < link2:
                    mask[j] = True
                    queue[tail] = j
                    tail += 1
    return mask
