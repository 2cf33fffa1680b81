"""Tracking small objects in the range readings, to tell what moves: :class:`RangeTracker`.

Sensors only: each step the tracker reads one scan (the ranges, in the sensor's ray order)
and the robot's pose (``info["pose"]``), never the map and never the simulator's
``info["moving_obstacles"]``. It

1. turns the hits into world points (the pose's rotation and translation);
2. segments them into clusters along the scan: consecutive rays (round the back for a
   360-degree sensor) whose hit points lie within ``cluster_gap_m`` of each other join; a
   ray at max range, or a jump farther than that, breaks the cluster (the fixed-threshold
   breakpoint detector of laser segmentation, e.g. Premebida and Nunes 2005);
3. keeps the clusters whose extent (largest distance between two of their points) is at
   most ``max_extent_m``: something small enough to move; a long wall is never tracked;
4. associates clusters to tracks by gated global nearest neighbour on the centroid (the
   closest track-cluster pair first, each used once, pairs farther than ``gate_m`` never:
   Bar-Shalom and Fortmann, *Tracking and Data Association*, 1988, ch. 2; Blackman,
   *Multiple-Target Tracking with Radar Applications*, 1986);
5. filters each track's centroid with an alpha-beta filter (constant velocity; gains
   ``alpha`` and ``beta = alpha^2 / (2 - alpha)``, Benedict and Bordner's relation, 1962;
   Kalata 1984), the velocity initialised from the first two centroids;
6. confirms a track after ``confirm_hits`` associated steps and deletes it after
   ``delete_misses`` steps in a row without a cluster (the M-of-N track management of the
   same texts, here k hits to confirm, m misses to delete);
7. marks a confirmed track as *moving* only when, for ``moving_steps`` steps in a row, its
   estimated speed exceeds ``moving_speed_mps`` and it violated free space either
   ``moving_violations`` times within the last ``moving_memory_steps`` or on more than
   ``free_space_lookback_steps`` steps in a row (an object coming straight at the robot
   violates on every step): one of its points came to lie
   where the scan of ``free_space_lookback_steps`` steps before had seen free space
   (entered), or one of its points of ``free_space_lookback_steps`` hits before lies in
   this scan's free space (vacated) (the free-space test of moving-object detection:
   Wang, Thorpe and Thrun 2003; Petrovskaya and Thrun 2009).

Why the free-space test: with a sparse scan (24 rays, 15 degrees apart) a wall far away
or seen at a slant breaks into clusters of one or two points, each small enough to track,
and as the robot drives the rays slide along the wall: the centroid of a static cluster
moves at about the robot's speed. Speed alone cannot tell that from a moving object. A
static surface never lies inside space a ray crossed, earlier or now; a moving object
enters space seen free and leaves space that is free now, so the test rejects the sliding.
The free space of a scan is taken between each pair of neighbouring rays up to the nearer
of their two ranges, less a margin (the wedge between two rays is not seen, only its
bounding rays are; the nearer range keeps a straight wall between them outside, and the
margin grows with the wedge's width so that a box's corner between them stays outside
too: ``free_space_corner_deg``). Something thin wholly inside a wedge (the 0.3 m end of
a U's arm from 2 m) still breaks the test once, when a ray first meets it; a moving
object breaks it each time it walks into or out of a ray, hence ``moving_violations``;
the thin static object's violation lasts only until the scan it is checked against is one
that saw it, at most ``free_space_lookback_steps`` steps, hence the run's length.

Limits, measured: a bar that moves lengthwise, broadside to the robot, looks to the rays
like a wall except at its two ends, which lie between rays most of the time; it is marked
moving only after two of its ends have crossed a ray (on ``UTrap-MovingBar`` with ``dwa``,
seeds 0-2, on 21-34 of 600 steps, and no static cluster on five static maps; see
docs/benchmark.md, "Moving obstacles").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from hvff_gym._config import check_finite, is_int

_INTS = (
    "confirm_hits",
    "delete_misses",
    "moving_steps",
    "moving_violations",
    "moving_memory_steps",
    "free_space_lookback_steps",
)


@dataclass(frozen=True)
class TrackerParams:
    """Tuning of :class:`RangeTracker` (all ours; the methods are cited in the module).

    Attributes:
        cluster_gap_m: Largest distance between the hit points of two neighbouring rays in
            one cluster [m]. Ours, 0.6 m: a 1 m bar within about 2.3 m (rays 15 degrees
            apart) is one cluster.
        max_extent_m: Largest extent of a tracked cluster [m]. Ours, 1.2 m: a 1 x 0.3 m bar
            (diagonal 1.04 m), not a wall.
        gate_m: Largest distance between a track's predicted centroid and a cluster's
            centroid for them to associate [m]. Ours, 0.5 m: a cluster's centroid jumps by
            up to a ray spacing when a ray starts or stops seeing it.
        alpha: Position gain of the alpha-beta filter, in ``(0, 1]``; ``beta = alpha^2 /
            (2 - alpha)``. Ours, 0.4 (beta 0.1).
        confirm_hits: Associated steps before a track is confirmed (k). Ours, 3.
        delete_misses: Steps in a row without a cluster before a track is deleted (m).
            Ours, 3.
        moving_speed_mps: Speed a confirmed track must exceed to count as moving [m/s].
            Ours, 0.1 m/s (the package's moving obstacles run at 0.3 m/s and more).
        moving_steps: Steps in a row above ``moving_speed_mps`` for a track to be moving.
            Ours, 5 (0.5 s at the default control step).
        moving_violations: Free-space violations needed, within the last
            ``moving_memory_steps``, for a track to be moving; a violation is a run of
            steps on which one of its points lay in free space seen
            ``free_space_lookback_steps`` before. Ours, 2: a thin static obstacle unseen
            between two rays (the 0.3 m end of the U's arm from 2 m) violates once, when a
            ray first meets it (for as many steps as the old scan had missed it); a moving
            object again each time it walks into a ray. A run longer than
            ``free_space_lookback_steps`` counts as enough on its own.
        moving_memory_steps: How long a violation counts [steps]. Ours, 30 (3 s): the
            package's 1 m bar at 0.3 m/s walks into a new ray every 1-2 s within 2-3 m.
        free_space_lookback_steps: Age of the scan whose free space a cluster's points are
            checked against [steps], >= 1, and the age of a track's own points checked
            against this scan. Ours, 15 (1.5 s): a 0.3 m/s obstacle has moved 0.45 m, more
            than a ray spacing within 1.7 m and more than the margin near a ray.
        free_space_margin_m: How far inside a past scan's free space a point must lie to
            violate it [m]. Ours, 0.2 m.
        free_space_corner_deg: The sharpest convex corner of a static obstacle the
            free-space test never mistakes for motion [deg], in ``(0, 180)``: along each ray
            the margin grows by a point's distance from the ray over ``tan(corner / 2)``,
            how far such a corner the ray missed by that much can stand in front of the
            ray's hit. Ours, 90 (every corner of a box); a sharper spike can violate once,
            and ``moving_violations`` rejects it.
        min_radius_m: Smallest radius given to a track [m]; a track's radius is the
            largest half-extent of its clusters, at least this (a sparse scan sees only
            part of an object). Ours, 0.3 m.
    """

    cluster_gap_m: float = 0.6
    max_extent_m: float = 1.2
    gate_m: float = 0.5
    alpha: float = 0.4
    confirm_hits: int = 3
    delete_misses: int = 3
    moving_speed_mps: float = 0.1
    moving_steps: int = 5
    moving_violations: int = 2
    moving_memory_steps: int = 30
    free_space_lookback_steps: int = 15
    free_space_margin_m: float = 0.2
    free_space_corner_deg: float = 90.0
    min_radius_m: float = 0.3

    def __post_init__(self) -> None:
        for name in _INTS:
            value = getattr(self, name)
            if not is_int(value) or value < 1:
                raise ValueError(f"TrackerParams.{name} must be an int >= 1, got {value!r}")
        check_finite(
            "TrackerParams.",
            ((f.name, getattr(self, f.name)) for f in fields(self) if f.name not in _INTS),
            strict=False,
        )
        for name in ("cluster_gap_m", "max_extent_m", "gate_m", "alpha"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"TrackerParams.{name} must be > 0, got {getattr(self, name)!r}")
        if not 0.0 < self.free_space_corner_deg < 180.0:
            raise ValueError(
                f"TrackerParams.free_space_corner_deg must be in (0, 180), got "
                f"{self.free_space_corner_deg!r}"
            )
        if self.alpha > 1.0:
            raise ValueError(f"TrackerParams.alpha must be in (0, 1], got {self.alpha!r}")

    @property
    def beta(self) -> float:
        """The alpha-beta filter's velocity gain, ``alpha^2 / (2 - alpha)`` (Benedict and
        Bordner 1962)."""
        return self.alpha * self.alpha / (2.0 - self.alpha)


@dataclass
class Track:
    """One tracked cluster (mutable: :class:`RangeTracker` updates it every step).

    Attributes:
        track_id: Unique within an episode, in order of creation.
        position_m: Filtered centroid ``(x, y)`` in the world frame [m].
        velocity_mps: Filtered velocity ``(vx, vy)`` [m/s] (0 until the second hit).
        radius_m: Radius of the disc the track stands for [m].
        hits: Steps with an associated cluster.
        misses: Steps in a row without one.
        fast_steps: Steps in a row with speed above ``moving_speed_mps``.
        violation_steps: The steps, within the last ``moving_memory_steps``, on which a
            violation began: one of its points lay in a past scan's free space, none had on
            the step before.
        violating: Whether one did on the last step.
        violating_steps: Steps in a row on which one did.
        history: Its clusters' points of the last ``free_space_lookback_steps`` hits
            (oldest first), for the vacated-space test.
        confirmed: Whether ``hits >= confirm_hits``.
        moving: Whether it counts as moving this step.
    """

    track_id: int
    position_m: np.ndarray
    velocity_mps: np.ndarray
    radius_m: float
    hits: int = 1
    misses: int = 0
    fast_steps: int = 0
    violation_steps: list[int] = field(default_factory=list)
    violating: bool = False
    violating_steps: int = 0
    history: list[np.ndarray] = field(default_factory=list, repr=False)
    confirmed: bool = False
    moving: bool = False

    @property
    def speed_mps(self) -> float:
        """Estimated speed [m/s]."""
        return float(math.hypot(self.velocity_mps[0], self.velocity_mps[1]))


@dataclass(frozen=True)
class Cluster:
    """A segment of one scan.

    Attributes:
        points_m: World hit points ``(P, 2)`` [m], in ray order.
        centroid_m: Their mean ``(x, y)`` [m].
        extent_m: Largest distance between two of them [m] (0 for one point).
    """

    points_m: np.ndarray
    centroid_m: np.ndarray
    extent_m: float


def segment(points_m: np.ndarray, hit: np.ndarray, gap_m: float, wrap: bool) -> list[Cluster]:
    """Split a scan's hit points into clusters of neighbouring rays.

    Args:
        points_m: World end point of every ray ``(N, 2)`` [m], in ray order.
        hit: Which rays hit something ``(N,)`` (a ray at max range breaks a cluster).
        gap_m: Largest distance between neighbouring hits of one cluster [m].
        wrap: Whether the last ray neighbours the first (a 360-degree sensor).

    Returns:
        The clusters in ray order (one that runs round the back starts at its first ray
        after the break).
    """
    n = points_m.shape[0]
    if n == 0 or not hit.any():
        return []
    step = np.linalg.norm(np.diff(points_m, axis=0, append=points_m[:1]), axis=1)
    joins = hit & np.roll(hit, -1) & (step <= gap_m)  # ray i joins ray i + 1
    if not wrap:
        joins[-1] = False
    if joins.all():
        starts = [0]  # one closed ring of hits
    else:
        breaks = np.nonzero(~joins)[0]
        starts = sorted(int(b + 1) % n for b in breaks)
    clusters = []
    for s in starts:
        if not hit[s]:
            continue
        idx = [s]
        i = s
        while joins[i] and len(idx) < n:
            i = (i + 1) % n
            idx.append(i)
        pts = points_m[idx]
        diff = pts[:, None, :] - pts[None, :, :]
        extent = float(np.sqrt((diff**2).sum(axis=-1)).max())
        clusters.append(Cluster(points_m=pts, centroid_m=pts.mean(axis=0), extent_m=extent))
    return clusters


class RangeTracker:
    """Tracks small clusters of range hits and tells which move (see the module).

    Args:
        ray_angles_rad: The sensor's ray angles in the robot frame ``(N,)`` [rad],
            increasing.
        max_range_m: The sensor's range [m]; a reading at it is no hit.
        dt_s: Time between two :meth:`update` calls [s] (the control step).
        params: Tuning; see :class:`TrackerParams`.
    """

    def __init__(
        self,
        ray_angles_rad: np.ndarray,
        max_range_m: float,
        dt_s: float,
        params: TrackerParams | None = None,
    ) -> None:
        self.params = params if params is not None else TrackerParams()
        angles = np.asarray(ray_angles_rad, dtype=np.float64)
        if angles.ndim != 1 or angles.shape[0] < 2 or np.any(np.diff(angles) <= 0.0):
            raise ValueError(
                f"RangeTracker: ray_angles_rad must be 1-D, increasing, with >= 2 rays, got "
                f"{angles!r}"
            )
        if not dt_s > 0.0:
            raise ValueError(f"RangeTracker: dt_s must be > 0, got {dt_s!r}")
        self.ray_angles_rad = angles
        self.max_range_m = float(max_range_m)
        self.dt_s = float(dt_s)
        spacing = float(np.mean(np.diff(angles)))
        self._corner_tan = math.tan(0.5 * math.radians(self.params.free_space_corner_deg))
        self.wrap = bool(angles[-1] - angles[0] + spacing >= 2.0 * math.pi - 1e-6)
        """Whether the last ray neighbours the first (a 360-degree sensor)."""
        self.reset()

    def reset(self) -> None:
        """Forget every track and past scan (a new episode)."""
        self.tracks: list[Track] = []
        self.clusters: list[Cluster] = []
        """The clusters of the last scan, tracked size or not."""
        self._scans: list[tuple[float, float, float, np.ndarray]] = []
        self._step = 0
        self._next_id = 0

    @property
    def moving_tracks(self) -> list[Track]:
        """The tracks that count as moving after the last :meth:`update`."""
        return [t for t in self.tracks if t.moving]

    def update(self, ranges_m: np.ndarray, pose: tuple[float, float, float]) -> list[Track]:
        """Read one scan taken at ``pose``; returns the tracks (confirmed or not).

        Args:
            ranges_m: The readings ``(N,)`` [m], in ray order.
            pose: The robot's ``(x, y, heading)`` [m, m, rad] when they were taken.
        """
        p = self.params
        x, y, heading = float(pose[0]), float(pose[1]), float(pose[2])
        r = np.asarray(ranges_m, dtype=np.float64)
        hit = r < self.max_range_m - 1e-9
        angles = self.ray_angles_rad + heading
        points = np.empty((r.shape[0], 2))
        points[:, 0] = x + r * np.cos(angles)
        points[:, 1] = y + r * np.sin(angles)
        self.clusters = segment(points, hit, p.cluster_gap_m, self.wrap)
        small = [c for c in self.clusters if c.extent_m <= p.max_extent_m]

        # Predict, then associate: the closest pair first (ties: track, then cluster order).
        dt = self.dt_s
        for t in self.tracks:
            t.position_m = t.position_m + t.velocity_mps * dt
        pairs = []
        for i, t in enumerate(self.tracks):
            for j, c in enumerate(small):
                d = float(np.hypot(*(c.centroid_m - t.position_m)))
                if d <= p.gate_m:
                    pairs.append((d, i, j))
        pairs.sort()
        used_t: set[int] = set()
        used_c: set[int] = set()
        matched: dict[int, int] = {}
        for _, i, j in pairs:
            if i in used_t or j in used_c:
                continue
            used_t.add(i)
            used_c.add(j)
            matched[i] = j

        old = self._scans[0] if len(self._scans) >= p.free_space_lookback_steps else None
        now = (x, y, heading, r)
        kept: list[Track] = []
        for i, t in enumerate(self.tracks):
            if i not in matched:
                t.misses += 1
                t.fast_steps = 0
                t.moving = False
                if t.misses < p.delete_misses:
                    kept.append(t)
                continue
            c = small[matched[i]]
            residual = c.centroid_m - t.position_m
            if t.hits == 1:
                # Second hit: the velocity from the two centroids (the position predicted
                # with zero velocity is the first centroid).
                t.velocity_mps = residual / dt
                t.position_m = c.centroid_m.copy()
            else:
                t.position_m = t.position_m + p.alpha * residual
                t.velocity_mps = t.velocity_mps + (p.beta / dt) * residual
            t.hits += 1
            t.misses = 0
            t.radius_m = max(t.radius_m, 0.5 * c.extent_m)
            t.confirmed = t.hits >= p.confirm_hits
            t.fast_steps = t.fast_steps + 1 if t.speed_mps > p.moving_speed_mps else 0
            violating = old is not None and self._violates(c.points_m, old)
            t.history.append(c.points_m)
            if len(t.history) > p.free_space_lookback_steps:
                # Vacated: where the track was then is free now (hits of the same track, so
                # a cluster the filter lost for some steps is older still: no harm).
                past = t.history.pop(0)
                violating = violating or bool(self.seen_free(past, now).any())
            if violating and not t.violating:
                t.violation_steps.append(self._step)
            t.violating = violating
            t.violating_steps = t.violating_steps + 1 if violating else 0
            while t.violation_steps and t.violation_steps[0] <= self._step - p.moving_memory_steps:
                t.violation_steps.pop(0)
            t.moving = (
                t.confirmed
                and t.fast_steps >= p.moving_steps
                and (
                    len(t.violation_steps) >= p.moving_violations
                    or t.violating_steps > p.free_space_lookback_steps
                )
            )
            kept.append(t)
        for j, c in enumerate(small):
            if j in used_c:
                continue
            track = Track(
                track_id=self._next_id,
                position_m=c.centroid_m.copy(),
                velocity_mps=np.zeros(2),
                radius_m=max(p.min_radius_m, 0.5 * c.extent_m),
                confirmed=p.confirm_hits <= 1,
            )
            track.history.append(c.points_m)
            if old is not None and self._violates(c.points_m, old):
                track.violating = True
                track.violating_steps = 1
                track.violation_steps.append(self._step)
            self._next_id += 1
            kept.append(track)
        self.tracks = kept

        self._scans.append(now)
        if len(self._scans) > p.free_space_lookback_steps:
            self._scans.pop(0)
        self._step += 1
        return self.tracks

    def seen_free(
        self, points_m: np.ndarray, scan: tuple[float, float, float, np.ndarray]
    ) -> np.ndarray:
        """Which world points lie in the free space a scan saw: between two neighbouring
        rays, and for each of the two nearer along it than its range, less a margin.

        The margin of ray ``k`` is ``free_space_margin_m + d_k / tan(corner / 2)``, ``d_k``
        the point's distance from the ray's line: a static convex corner of at least
        ``free_space_corner_deg`` that the ray missed by ``d_k`` stands out in front of
        the ray's hit by at most that much; a straight wall between the two rays stays
        behind the nearer hit (its range is monotone between them, or within a few
        centimetres of it where its foot lies between them).

        Args:
            points_m: World points ``(P, 2)`` [m].
            scan: ``(x, y, heading, ranges_m)`` of the scan.

        Returns:
            ``(P,)`` booleans.
        """
        sx, sy, sh, r = scan
        dx = points_m[:, 0] - sx
        dy = points_m[:, 1] - sy
        angles = self.ray_angles_rad
        n = angles.shape[0]
        bearing = np.mod(np.arctan2(dy, dx) - sh - angles[0], 2.0 * math.pi) + angles[0]
        hi = np.searchsorted(angles, bearing, side="right")  # ray after the bearing
        if self.wrap:
            inside = np.ones(points_m.shape[0], dtype=bool)
            lo_i, hi_i = (hi - 1) % n, hi % n
        else:
            inside = (hi >= 1) & (hi <= n - 1)
            lo_i, hi_i = np.clip(hi - 1, 0, n - 1), np.clip(hi, 0, n - 1)
        free = inside
        for k in (lo_i, hi_i):
            a = angles[k] + sh
            c, s = np.cos(a), np.sin(a)
            along = c * dx + s * dy
            lateral = np.abs(c * dy - s * dx)
            margin = self.params.free_space_margin_m + lateral / self._corner_tan
            free = free & (along < r[k] - margin)
        return free

    def _violates(self, points_m: np.ndarray, scan: tuple[float, float, float, np.ndarray]) -> bool:
        return bool(self.seen_free(points_m, scan).any())


__all__ = ["Cluster", "RangeTracker", "Track", "TrackerParams", "segment"]
