"""Simulated range sensor: a ring of rays cast against the static segments of a scene.

Two implementations answer the same question:

* :class:`RayCaster` (the hot path) intersects each ray with the static segments near the
  robot, bucketed in a precomputed grid, in a compiled loop (``_kernels``, numba);
* :func:`pymunk_ranges` asks pymunk's ``segment_query_first`` ray by ray. It is the reference
  the fast caster is tested against (agreement to 1e-6 m) and is about 5x slower.

Ranges are measured from the robot's centre, so a reading below the robot radius means the
robot touches something. A ray that hits nothing reads ``max_range_m``.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from hvff_gym.sim import _kernels
from hvff_gym.sim.config import RangeSensorConfig
from hvff_gym.sim.scene import SimScene

FloatArray = np.ndarray


def scene_segments(scene: SimScene) -> FloatArray:
    """All static segments (walls first, then every obstacle edge) as ``(M, 4)`` rows.

    Each row is ``x0, y0, x1, y1`` [m]; an obstacle's edges run from each vertex to the next,
    the closing edge last. Known and unknown obstacles are both included: they are physically
    present.
    """
    rows: list[tuple[float, float, float, float]] = []
    for (x0, y0), (x1, y1) in scene.wall_segments():
        rows.append((x0, y0, x1, y1))
    for v in scene.obstacles:
        for i, (x0, y0) in enumerate(v):
            x1, y1 = v[(i + 1) % len(v)]
            rows.append((x0, y0, x1, y1))
    return np.asarray(rows, dtype=np.float64)


class RayCaster:
    """Fast ray casting against a fixed set of segments.

    Segments are bucketed in a uniform grid: for each cell, the segments that come within
    ``max_range_m`` of any point of the cell. A cast then only tests the candidates of the
    origin's cell, which keeps the cost flat in large fields.

    The buckets are built segment by segment (each visits only the cells near it) and stored
    flat, one offset per cell, so building costs time and memory in proportion to the
    segments' reach, not to the field's area: an empty cell costs one integer. (A list of
    arrays per cell took 18 s and 400 MB for a 1,000 m field.)

    Args:
        segments: ``(M, 4)`` rows ``x0, y0, x1, y1`` [m].
        size_m: Field size ``(W, H)`` [m] covered by the bucket grid.
        max_range_m: Sensor range [m].
        cell_m: Bucket size [m].
    """

    def __init__(
        self,
        segments: FloatArray,
        size_m: tuple[float, float],
        max_range_m: float,
        cell_m: float = 1.0,
    ) -> None:
        self.segments = np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 4)
        self.max_range_m = float(max_range_m)
        self.cell_m = float(cell_m)
        self._nx = max(1, math.ceil(size_m[0] / cell_m))
        self._ny = max(1, math.ceil(size_m[1] / cell_m))
        p = self.segments[:, 0:2]
        e = self.segments[:, 2:4] - p
        self._p = np.ascontiguousarray(p)
        self._e = np.ascontiguousarray(e)
        self._offsets, self._cell_p, self._cell_e = self._build_buckets()
        self._views: dict[int, tuple[FloatArray, FloatArray]] = {}

    def _build_buckets(self) -> tuple[np.ndarray, FloatArray, FloatArray]:
        # A segment is a candidate for a cell if its distance to the cell centre is at most
        # range + half the cell diagonal: a conservative superset of what any origin in the
        # cell can see. Each cell's candidates are in the order of the rows. Compiled: in
        # numpy, one segment at a time, 10,000 edges took 1.5 s.
        reach = self.max_range_m + 0.5 * math.sqrt(2.0) * self.cell_m + 1e-9
        offsets, segs = _kernels.bucket_segments(
            self.segments, self.cell_m, self._nx, self._ny, reach
        )
        return offsets, np.ascontiguousarray(self._p[segs]), np.ascontiguousarray(self._e[segs])

    def _candidates(self, x: float, y: float) -> tuple[FloatArray, FloatArray]:
        i = min(max(int(x / self.cell_m), 0), self._nx - 1)
        j = min(max(int(y / self.cell_m), 0), self._ny - 1)
        c = i * self._ny + j
        views = self._views.get(c)
        if views is None:  # slices of C-contiguous rows: contiguous views, no copy
            a, b = int(self._offsets[c]), int(self._offsets[c + 1])
            views = self._views[c] = (self._cell_p[a:b], self._cell_e[a:b])
        return views

    @property
    def nbytes(self) -> int:
        """Memory held by the bucket grid [bytes]."""
        return int(self._offsets.nbytes + self._cell_p.nbytes + self._cell_e.nbytes)

    def __getstate__(self) -> dict[str, object]:
        state = self.__dict__.copy()
        state["_views"] = {}  # views would pickle as copies; they are rebuilt on demand
        return state

    def cast(
        self, x_m: float, y_m: float, heading_rad: float, ray_angles_rad: FloatArray
    ) -> FloatArray:
        """Distance along each ray to the first segment, capped at max range.

        Args:
            x_m: Ray origin x [m].
            y_m: Ray origin y [m].
            heading_rad: Angle the ray angles are relative to [rad].
            ray_angles_rad: Ray directions relative to ``heading_rad``, shape ``(N,)``.

        Returns:
            Ranges ``(N,)`` [m] in ``[0, max_range_m]``.
        """
        p, e = self._candidates(x_m, y_m)
        out = np.empty(ray_angles_rad.shape[0])
        _kernels.cast_rays(x_m, y_m, heading_rad, ray_angles_rad, p, e, self.max_range_m, out)
        return out

    def min_distance(self, x_m: float, y_m: float) -> float:
        """Exact distance from ``(x_m, y_m)`` to the nearest segment [m].

        The point's bucket holds every segment within ``max_range_m``, so a nearest
        candidate inside that range is the true nearest; otherwise all segments are checked.
        """
        p, e = self._candidates(x_m, y_m)
        d = float(_kernels.min_distance(x_m, y_m, p, e))
        if d <= self.max_range_m:
            return d
        return float(_kernels.min_distance(x_m, y_m, self._p, self._e))


def segment_point_distances(segment: FloatArray, points: FloatArray) -> FloatArray:
    """Euclidean distance from each of ``points`` ``(K, 2)`` to ``segment`` ``(4,)`` [m].

    The plain numpy form of the test that builds the bucket grid (the compiled
    ``_kernels.bucket_segments``); the tests hold the kernel to it.
    """
    p = segment[0:2]
    e = segment[2:4] - p
    w = points - p
    ee = float(e[0] * e[0] + e[1] * e[1])
    safe = ee if ee > 0.0 else 1.0
    u = np.clip((w[:, 0] * e[0] + w[:, 1] * e[1]) / safe, 0.0, 1.0)
    d = w - u[:, None] * e
    return np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])


def apply_noise(
    ranges_m: FloatArray, config: RangeSensorConfig, rng: np.random.Generator
) -> FloatArray:
    """Perturb ranges with Gaussian noise and dropout drawn from ``rng``, in place.

    Noise is drawn for every ray on every call (also for dropped rays) so that the number of
    draws, and hence the generator's state, does not depend on the scene.
    """
    if config.noise_std_m > 0.0:
        ranges_m += rng.normal(0.0, config.noise_std_m, size=ranges_m.shape)
    if config.dropout_prob > 0.0:
        ranges_m[rng.random(ranges_m.shape) < config.dropout_prob] = config.max_range_m
    np.clip(ranges_m, 0.0, config.max_range_m, out=ranges_m)
    return ranges_m


def pymunk_ranges(
    space: pymunk.Space,
    origin: tuple[float, float],
    directions: FloatArray,
    max_range_m: float,
    shape_filter: pymunk.ShapeFilter,
) -> FloatArray:
    """Reference ranges from pymunk's ``segment_query_first``, one query per ray.

    ``shape_filter`` must exclude the robot's own shape (pymunk 7 queries return every shape,
    sensors included, unless filtered by category).
    """
    out = np.full(directions.shape[0], float(max_range_m))
    ox, oy = origin
    for k, (dx, dy) in enumerate(directions):
        end = (ox + max_range_m * dx, oy + max_range_m * dy)
        info = space.segment_query_first((ox, oy), end, 0.0, shape_filter)
        if info is not None:
            out[k] = info.alpha * max_range_m
    return out
