"""Seeded moving obstacles for any workspace: :func:`with_moving_obstacles`.

Used by the moving trap families (``hvff-bench --families moving``,
:mod:`hvff_gym.bench.families`) and by ``HVFF-Random-v0``'s ``moving_obstacles=``. Each
obstacle is a small box (:data:`BOX_SIDE_RANGE_M` a side, a person or a cart) with one of
three motions, taken in turn from a seeded offset so that a map of three or more has them
all (where :data:`TRIES` draws find no place for one, the next motion is tried):

* ``waypoints`` (``ping-pong``): a lane *across* the start-goal line, perpendicular to it
  at a point 10-90 % of the way, as long as the statics allow (at most
  :data:`MAX_LANE_M`, at least ``MIN_LANE_M / 2`` each side of the line); the box starts
  at one end;
* ``velocity``: a constant velocity in a random direction, reflected off walls and
  statics;
* ``random-walk``: a new heading every 1.5-4 s, drawn from the episode's seed.

Every obstacle starts clear of the static obstacles and the field walls by
:data:`STATIC_CLEARANCE_M`, of the robot's start and the goal by ``endpoint_clearance_m``
(default 1 m, polygon to point), and of the other moving obstacles' start poses by
:data:`MOVING_GAP_M`. So that it does move: a lane's every leg is clear of the statics (the
format demands it), and a velocity's or random walk's first :data:`FREE_RUN_M` along its
initial direction is clear (a random walk's first heading is drawn by the simulation, so
its box must have that much room in at least 6 of 8 directions). A waypoint lane also stays
``robot radius + 0.25 m`` from the start and the goal, so that it never parks on either.
Speeds are drawn uniformly from ``speed_range_mps``. When its next step would meet the robot,
a lane waits (``on_block="wait"``, as a person in a corridor) and a velocity or random walk
turns back (``"reverse"``: it bounces off the robot as off a wall, and never stands before a
robot that stands still); neither ever drives into the robot.

The draws come from ``np.random.default_rng([seed, MOVING_TAG])`` for an int seed, a
stream of their own: the static workspace is untouched, so ``with_moving_obstacles(ws, n,
s)`` is ``ws`` plus ``n`` moving obstacles, the same for the same arguments, bitwise.
:func:`moving_count` and :func:`moving_speed_range_mps` scale the count and speeds with a
difficulty as the moving families do.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from hvff_gym.workspace.model import Motion, MovingObstacle, Workspace
from hvff_gym.workspace.parse_motion import swept_hull
from hvff_gym.workspace.procedural_params import GenerationError

__all__ = [
    "DEFAULT_SPEED_RANGE_MPS",
    "MOVING_TAG",
    "moving_count",
    "moving_speed_range_mps",
    "with_moving_obstacles",
]

MOVING_TAG = 0x6D6F7670
"""Mixed into an int seed (``default_rng([seed, MOVING_TAG])``): the moving obstacles' draws
are no other generator's, so the static map of the same seed is unchanged."""

DEFAULT_SPEED_RANGE_MPS = (0.15, 0.5)
"""Default ``(min, max)`` speed of a generated moving obstacle [m/s]."""

BOX_SIDE_RANGE_M = (0.4, 0.6)
"""Side lengths of a generated box [m], each side drawn on its own."""

STATIC_CLEARANCE_M = 0.2
"""Least distance from a start pose (and a lane) to every static obstacle and wall [m]."""

MOVING_GAP_M = 0.5
"""Least distance between two generated obstacles' start poses [m]."""

FREE_RUN_M = 1.0
"""Room a velocity or random walk has along its first direction, clear of statics [m]."""

MIN_LANE_M = 1.5
"""Shortest waypoint lane [m], half of it on each side of the start-goal line at least; a
shorter one is redrawn elsewhere."""

MAX_LANE_M = 8.0
"""Longest waypoint lane [m] (half of it each side of the start-goal line at most)."""

TRIES = 200
"""Random placements tried per obstacle before :class:`GenerationError`."""

_KINDS = ("waypoints", "velocity", "random-walk")
_LANE_STEP_M = 0.25


def moving_count(difficulty: float) -> int:
    """The moving families' obstacle count at ``difficulty`` in ``[0, 1]``:
    ``round(1 + 4 * difficulty)`` (1 to 5)."""
    return round(1.0 + 4.0 * difficulty)


def moving_speed_range_mps(difficulty: float) -> tuple[float, float]:
    """The moving families' speed range at ``difficulty`` in ``[0, 1]`` [m/s]:
    ``(0.15, 0.15 + 0.35 * difficulty)``, so 0.15-0.5 m/s at difficulty 1."""
    lo = DEFAULT_SPEED_RANGE_MPS[0]
    return (lo, lo + (DEFAULT_SPEED_RANGE_MPS[1] - lo) * float(difficulty))


class _Placer:
    """The constraints of one call: statics, field, endpoints, obstacles placed so far."""

    def __init__(self, ws: Workspace, endpoint_clearance_m: float) -> None:
        self.ws = ws
        self.statics = shapely.union_all([o.polygon for o in ws.obstacles])
        self.start = Point(ws.start.x, ws.start.y)
        self.goal = Point(ws.goal.x, ws.goal.y)
        self.endpoint_clearance_m = endpoint_clearance_m
        self.placed: list[Polygon] = [m.polygon for m in ws.moving_obstacles]

    def in_field(self, region: Polygon) -> bool:
        x0, y0, x1, y1 = region.bounds
        w, h = self.ws.size_m
        c = STATIC_CLEARANCE_M
        return x0 >= c and y0 >= c and x1 <= w - c and y1 <= h - c

    def clear_of_statics(self, region: Polygon) -> bool:
        return self.in_field(region) and (
            self.statics.is_empty or region.distance(self.statics) >= STATIC_CLEARANCE_M
        )

    def start_pose_fits(self, poly: Polygon) -> bool:
        return (
            self.clear_of_statics(poly)
            and poly.distance(self.start) >= self.endpoint_clearance_m
            and poly.distance(self.goal) >= self.endpoint_clearance_m
            and all(poly.distance(p) >= MOVING_GAP_M for p in self.placed)
        )

    def runs_free(self, verts: list[tuple[float, float]], heading_rad: float) -> bool:
        d = (FREE_RUN_M * math.cos(heading_rad), FREE_RUN_M * math.sin(heading_rad))
        return self.clear_of_statics(swept_hull(verts, (0.0, 0.0), d))


def _box(rng: np.random.Generator, cx: float, cy: float) -> list[tuple[float, float]]:
    hw, hh = (0.5 * float(rng.uniform(*BOX_SIDE_RANGE_M)) for _ in range(2))
    # Corners rounded to the millimetre (the anchor too): files stay readable, round-trips exact.
    x0, x1, y0, y1 = (round(v, 3) for v in (cx - hw, cx + hw, cy - hh, cy + hh))
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def _centre(verts: list[tuple[float, float]]) -> tuple[float, float]:
    return (0.5 * (verts[0][0] + verts[2][0]), 0.5 * (verts[0][1] + verts[2][1]))


def _lane(
    p: _Placer, rng: np.random.Generator, speed_mps: float
) -> tuple[list[tuple[float, float]], Motion] | None:
    """A ping-pong lane across the start-goal line, or None if this draw does not fit."""
    sx, sy, gx, gy = p.ws.start.x, p.ws.start.y, p.ws.goal.x, p.ws.goal.y
    length = math.hypot(gx - sx, gy - sy)
    nx, ny = -(gy - sy) / length, (gx - sx) / length  # unit normal of the start-goal line
    t = float(rng.uniform(0.1, 0.9))
    mid = (sx + t * (gx - sx), sy + t * (gy - sy))
    verts = _box(rng, *mid)
    c = _centre(verts)
    keep_off = p.ws.robot_radius_m + 0.25

    def fits(a: float, b: float) -> bool:
        region = swept_hull(verts, (a * nx, a * ny), (b * nx, b * ny))
        return (
            p.clear_of_statics(region)
            and region.distance(p.start) >= keep_off
            and region.distance(p.goal) >= keep_off
        )

    if not fits(0.0, 0.0):
        return None
    reach = []
    for sign in (1.0, -1.0):  # as far as the statics allow each way, up to MAX_LANE_M / 2
        r = 0.0
        while r + _LANE_STEP_M <= 0.5 * MAX_LANE_M and fits(0.0, sign * (r + _LANE_STEP_M)):
            r += _LANE_STEP_M
        reach.append(r)
    if min(reach) < 0.5 * MIN_LANE_M or not fits(reach[0], -reach[1]):
        return None
    ends = [(round(c[0] + s * r * nx, 3), round(c[1] + s * r * ny, 3)) for s, r in
            ((1.0, reach[0]), (-1.0, reach[1]))]  # fmt: skip
    if rng.random() < 0.5:
        ends.reverse()
    # The box starts at the first end: its vertices moved from the draw's centre to there.
    shift = (ends[0][0] - c[0], ends[0][1] - c[1])
    moved = [(round(x + shift[0], 3), round(y + shift[1], 3)) for x, y in verts]
    anchor = _centre(moved)
    ends = [anchor, (round(anchor[0] + ends[1][0] - ends[0][0], 3),
                     round(anchor[1] + ends[1][1] - ends[0][1], 3))]  # fmt: skip
    if not p.start_pose_fits(Polygon(moved)):
        return None
    motion = Motion(
        "waypoints", speed_mps=speed_mps, waypoints=tuple(ends), mode="ping-pong", on_block="wait"
    )
    return moved, motion


def _free(
    p: _Placer, rng: np.random.Generator, kind: str, speed_mps: float
) -> tuple[list[tuple[float, float]], Motion] | None:
    """A velocity or random walk at a random free spot, or None if this draw does not fit."""
    w, h = p.ws.size_m
    verts = _box(rng, float(rng.uniform(0.0, w)), float(rng.uniform(0.0, h)))
    if not p.start_pose_fits(Polygon(verts)):
        return None
    if kind == "velocity":
        heading = float(rng.uniform(0.0, 2.0 * math.pi))
        if not p.runs_free(verts, heading):
            return None
        v = (round(speed_mps * math.cos(heading), 4), round(speed_mps * math.sin(heading), 4))
        if math.hypot(*v) <= 0.0:
            return None
        return verts, Motion(
            "velocity", speed_mps=math.hypot(*v), velocity_mps=v, on_block="reverse"
        )
    open_ways = sum(p.runs_free(verts, k * math.pi / 4.0) for k in range(8))
    if open_ways < 6:
        return None
    every = round(float(rng.uniform(1.5, 4.0)), 2)
    return verts, Motion("random-walk", speed_mps=speed_mps, turn_every_s=every, on_block="reverse")


def with_moving_obstacles(
    ws: Workspace,
    count: int,
    rng_or_seed: int | np.random.Generator,
    speed_range_mps: tuple[float, float] = DEFAULT_SPEED_RANGE_MPS,
    endpoint_clearance_m: float = 1.0,
) -> Workspace:
    """``ws`` with ``count`` seeded moving obstacles added (see the module docstring).

    Args:
        ws: A validated workspace; its static obstacles, start, goal, name and any moving
            obstacles it has are kept (the new ones come after them).
        count: How many to add, an int ``>= 0`` (0 returns ``ws`` itself).
        rng_or_seed: An int ``>= 0`` (draws from ``default_rng([seed, MOVING_TAG])``) or a
            ``np.random.Generator`` to draw from (it advances).
        speed_range_mps: ``(min, max)`` speed [m/s], ``0 < min <= max <= 5``.
        endpoint_clearance_m: Least distance from each start pose to the robot's start and
            to the goal [m], ``>= robot radius``.

    Returns:
        A validated workspace; its description ends with what was added and the seed.

    Raises:
        ValueError: for a bad count, seed, speed range or clearance.
        GenerationError: if an obstacle finds no place in :data:`TRIES` draws (a field too
            full for ``count``).
    """
    if not (isinstance(count, (int, np.integer)) and not isinstance(count, bool) and count >= 0):
        raise ValueError(f"with_moving_obstacles(count=...) takes an int >= 0, got {count!r}")
    lo_hi = tuple(speed_range_mps) if isinstance(speed_range_mps, (list, tuple)) else ()
    if not (
        len(lo_hi) == 2
        and all(isinstance(v, (int, float, np.floating, np.integer)) for v in lo_hi)
        and not any(isinstance(v, bool) for v in lo_hi)
        and 0.0 < lo_hi[0] <= lo_hi[1] <= 5.0
    ):
        raise ValueError(
            f"with_moving_obstacles(speed_range_mps=...) takes (min, max) with "
            f"0 < min <= max <= 5 m/s, got {speed_range_mps!r}"
        )
    if not (math.isfinite(endpoint_clearance_m) and endpoint_clearance_m >= ws.robot_radius_m):
        raise ValueError(
            f"with_moving_obstacles(endpoint_clearance_m=...) must be at least the robot "
            f"radius {ws.robot_radius_m:g} m, got {endpoint_clearance_m!r}"
        )
    if isinstance(rng_or_seed, np.random.Generator):
        rng, seed_text = rng_or_seed, "a caller's np.random.Generator"
    elif (
        isinstance(rng_or_seed, (int, np.integer))
        and not isinstance(rng_or_seed, bool)
        and rng_or_seed >= 0
    ):
        rng = np.random.default_rng([int(rng_or_seed), MOVING_TAG])
        seed_text = f"seed {int(rng_or_seed)}"
    else:
        raise ValueError(
            f"with_moving_obstacles(rng_or_seed=...) takes an int >= 0 or a "
            f"np.random.Generator, got {rng_or_seed!r}"
        )
    if count == 0:
        return ws
    p = _Placer(ws, float(endpoint_clearance_m))
    offset = int(rng.integers(len(_KINDS)))
    added: list[MovingObstacle] = []
    for i in range(int(count)):
        got = None
        for k in range(len(_KINDS)):  # its own kind first, then the next ones
            kind = _KINDS[(offset + i + k) % len(_KINDS)]
            for _ in range(TRIES):
                speed = round(float(rng.uniform(lo_hi[0], lo_hi[1])), 3)
                got = _lane(p, rng, speed) if kind == "waypoints" else _free(p, rng, kind, speed)
                if got is not None:
                    break
            if got is not None:
                break
        if got is None:
            raise GenerationError(
                f"with_moving_obstacles({ws.name!r}, count={count}, {seed_text}): no place "
                f"for moving obstacle {i + 1} in {TRIES} draws of each motion; add fewer"
            )
        verts, motion = got
        p.placed.append(Polygon(verts))
        added.append(MovingObstacle(vertices=tuple(verts), motion=motion))
    kinds = ", ".join(f"{sum(m.motion.type == k for m in added)} {k}" for k in _KINDS)
    description = (
        f"{ws.description} Plus {count} moving obstacles "
        f"(hvff_gym.workspace.moving_procedural, {seed_text}): {kinds}; "
        f"{lo_hi[0]:g}-{lo_hi[1]:g} m/s; lanes wait for the robot, the others turn back."
    )
    out = dataclasses.replace(
        ws, description=description, moving_obstacles=(*ws.moving_obstacles, *added)
    )
    # Through the validator, as every workspace: the format's checks hold for what we made.
    return Workspace.from_dict(out.to_dict(), source=ws.source)
