"""RangeTracker on synthetic scans: a moving box's velocity, static walls and corners never
moving while the robot drives past, track deletion, and the parameters' validation."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from hvff_gym.policies.range_tracker import RangeTracker, TrackerParams, segment

RAYS = 2.0 * math.pi * np.arange(24) / 24  # the package's default sensor: 24 rays, 360 deg
RANGE_M = 4.0
DT_S = 0.1


def box(cx: float, cy: float, half_x: float, half_y: float) -> list[tuple[Any, Any]]:
    """The four sides of an axis-aligned rectangle as segments."""
    c = [(cx - half_x, cy - half_y), (cx + half_x, cy - half_y), (cx + half_x, cy + half_y),
         (cx - half_x, cy + half_y)]  # fmt: skip
    return [(c[i], c[(i + 1) % 4]) for i in range(4)]


def scan(pose: tuple[float, float, float], segments: list[tuple[Any, Any]]) -> np.ndarray:
    """Exact ranges of the rays from ``pose`` against ``segments`` (max range if none)."""
    x, y, heading = pose
    if not segments:
        return np.full(RAYS.shape[0], RANGE_M)
    a = RAYS + heading
    ux, uy = np.cos(a)[:, None], np.sin(a)[:, None]
    seg = np.asarray(segments, dtype=np.float64)  # (M, 2, 2)
    ax, ay = seg[:, 0, 0][None, :], seg[:, 0, 1][None, :]
    ex, ey = (seg[:, 1, 0] - seg[:, 0, 0])[None, :], (seg[:, 1, 1] - seg[:, 0, 1])[None, :]
    den = ux * ey - uy * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((ax - x) * ey - (ay - y) * ex) / den
        s = ((ax - x) * uy - (ay - y) * ux) / den
    ok = (np.abs(den) > 1e-12) & (t > 0.0) & (s >= 0.0) & (s <= 1.0)
    return np.minimum(np.where(ok, t, np.inf).min(axis=1), RANGE_M)


def tracker(**kwargs: Any) -> RangeTracker:
    return RangeTracker(RAYS, RANGE_M, DT_S, TrackerParams(**kwargs))


def track_box(
    start: tuple[float, float],
    velocity: tuple[float, float],
    half: tuple[float, float],
    pose_at: Any,
    steps: int = 60,
) -> tuple[int | None, np.ndarray]:
    """Run a box past the tracker: the first step a track within 0.6 m of the box is
    moving (None: never) and the velocity of that track on every later step ``(S, 2)``."""
    tr = tracker()
    first = None
    seen = []
    for k in range(steps):
        pose = pose_at(k)
        centre = np.array(start) + np.array(velocity) * DT_S * k
        tr.update(scan(pose, box(*centre, *half)), pose)
        near = [t for t in tr.moving_tracks if np.hypot(*(t.position_m - centre)) < 0.6]
        assert len(tr.moving_tracks) == len(near)  # nothing else moves
        if near:
            first = k if first is None else first
            seen.append(near[0].velocity_mps.copy())
    return first, np.array(seen).reshape(-1, 2)


def test_a_bar_coming_at_the_robot_is_moving_with_its_velocity() -> None:
    # The package's bar (0.3 x 1.0 m) 3 m ahead, coming at 0.3 m/s; the robot stands.
    first, v = track_box((3.0, 0.5), (-0.3, 0.0), (0.15, 0.5), lambda k: (0.0, 0.0, 0.0))
    assert first is not None and first <= 30  # within 3 s
    # Along the rays the hits move with the bar: the radial speed is exact at every step.
    assert np.abs(v[:, 0] + 0.3).max() < 0.02
    # Across them a centroid of 1-3 hits jumps when a ray starts or stops meeting the bar
    # (measured: 0.56 m/s on the step it is first called moving, decaying to 0.09 m/s as
    # the bar nears and the rays meeting it change); the mean holds to a third of its speed.
    assert abs(v[:, 1].mean()) < 0.1


def test_a_bar_crossing_in_front_is_moving_with_its_velocity() -> None:
    # The bar lengthwise, 1.5 m ahead, crossing from the right at 0.3 m/s.
    first, v = track_box((1.5, -1.5), (0.0, 0.3), (0.15, 0.5), lambda k: (0.0, 0.0, 0.0))
    assert first is not None and first <= 30
    assert np.abs(v.mean(axis=0) - (0.0, 0.3)).max() < 0.05
    assert np.abs(v - (0.0, 0.3)).max() < 0.2


def test_a_box_seen_from_a_driving_robot() -> None:
    # The robot drives along x at 0.4 m/s; a 0.5 m box crosses its path 3 m ahead at 0.3
    # m/s. The rays' sliding over the box's face (the robot's own motion) biases the
    # estimate low (measured: 0.19 m/s on the mean), the direction holds.
    first, v = track_box((3.0, -1.5), (0.0, 0.3), (0.25, 0.25), lambda k: (0.04 * k, 0.0, 0.0))
    assert first is not None and first <= 40
    assert v.shape[0] >= 10
    assert np.abs(v[:, 0]).max() < 0.1 and 0.1 < v[:, 1].mean() < 0.4


def test_a_small_box_crossing_far_away_is_not_seen_to_move() -> None:
    # A sensor limit, kept honest: a 0.4 m box 2 m away is met by one ray at a time (they
    # are 0.52 m apart there), whose hit on its near face stays put while it slides across:
    # no speed to measure, so the tracker never calls it moving.
    first, _ = track_box((2.0, -1.2), (0.0, 0.3), (0.2, 0.2), lambda k: (0.0, 0.0, 0.0))
    assert first is None


def room() -> list[tuple[Any, Any]]:
    """A 10 x 6 m room with a 1 x 1 m box (four convex corners) and an L of two walls (a
    concave corner) inside."""
    walls = box(0.0, 0.0, 5.0, 3.0)
    walls += box(1.0, 1.5, 0.5, 0.5)
    walls += [((-3.0, -2.0), (-3.0, -0.8)), ((-3.0, -2.0), (-1.8, -2.0))]
    return walls


@pytest.mark.parametrize("heading", [0.0, 0.3])
def test_static_walls_and_corners_never_move_while_the_robot_drives_past(heading: float) -> None:
    # The robot drives 8 m along the room (0.5 m/s) past the box and the L, turned by
    # `heading` so that rays meet the walls at other slants. The sparse rays slide along
    # the walls: static clusters' centroids move at about the robot's speed (checked, so
    # that the test could fail), yet none may count as moving.
    tr = tracker()
    fast = 0
    for k in range(160):
        pose = (-4.0 + 0.05 * k, -0.4, heading)
        tr.update(scan(pose, room()), pose)
        assert not tr.moving_tracks, (k, [(t.position_m, t.velocity_mps) for t in tr.tracks])
        fast += sum(t.confirmed and t.fast_steps >= 5 for t in tr.tracks)
    assert fast > 20  # the speed condition alone would have marked them


def test_a_static_corner_turning_robot() -> None:
    # Turning on the spot beside the box: every ray sweeps across its corners.
    tr = tracker()
    for k in range(120):
        pose = (0.0, 0.3, 0.1 * k)
        tr.update(scan(pose, room()), pose)
        assert not tr.moving_tracks


def test_tracks_are_confirmed_after_k_hits_and_deleted_after_m_misses() -> None:
    tr = tracker(confirm_hits=3, delete_misses=4)
    pose = (0.0, 0.0, 0.0)
    obstacle = box(2.0, 0.0, 0.2, 0.2)
    for k in range(3):
        (track,) = tr.update(scan(pose, obstacle), pose)
        assert track.confirmed == (k >= 2)
    track_id = track.track_id
    for k in range(4):
        tracks = tr.update(scan(pose, []), pose)  # the box is gone
        assert [t.track_id for t in tracks] == ([track_id] if k < 3 else [])
    tr.reset()
    assert tr.tracks == [] and tr.update(scan(pose, obstacle), pose)[0].track_id == 0


def test_long_walls_are_not_tracked_and_segments_break_on_gaps() -> None:
    tr = tracker()
    pose = (0.0, 0.0, 0.0)
    tr.update(scan(pose, [((1.0, -3.0), (1.0, 3.0))]), pose)  # a wall 1 m ahead
    (long,) = [c for c in tr.clusters if c.extent_m > 1.2]  # its near part: +-45 deg
    assert long.points_m.shape[0] == 7 and abs(long.centroid_m[1]) < 1e-9
    # Far along it the hits are more than cluster_gap_m apart: small clusters, tracked
    # (and never moving: see above); the long one is not.
    assert tr.tracks and all(abs(t.position_m[1]) > 1.0 for t in tr.tracks)
    pts = np.array([[0.0, 0.0], [0.5, 0.0], [2.0, 0.0], [2.3, 0.0]])
    hit = np.array([True, True, True, True])
    assert [len(c.points_m) for c in segment(pts, hit, 0.6, wrap=False)] == [2, 2]
    assert [len(c.points_m) for c in segment(pts, hit, 2.0, wrap=False)] == [4]
    hit[1] = False
    assert [len(c.points_m) for c in segment(pts, hit, 2.0, wrap=False)] == [1, 2]
    # Round the back of a 360-degree scan: the last point joins the first.
    ring = np.array([[0.0, 0.0], [5.0, 0.0], [0.1, 0.0]])
    assert sorted(len(c.points_m) for c in segment(ring, np.ones(3, bool), 0.6, wrap=True)) == [
        1,
        2,
    ]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"confirm_hits": 0}, "confirm_hits"),
        ({"delete_misses": 1.5}, "delete_misses"),
        ({"alpha": 1.5}, "alpha"),
        ({"gate_m": 0.0}, "gate_m"),
        ({"free_space_corner_deg": 180.0}, "free_space_corner_deg"),
        ({"moving_speed_mps": math.nan}, "moving_speed_mps"),
    ],
)
def test_params_are_validated(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        TrackerParams(**kwargs)
    with pytest.raises(ValueError, match="increasing"):
        RangeTracker(RAYS[::-1], RANGE_M, DT_S)
