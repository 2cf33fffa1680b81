"""Validation of moving obstacles (an obstacle's ``motion``) in a parsed workspace file.

:mod:`hvff_gym.workspace.parse` calls :func:`moving_obstacle` for each obstacle with a
``motion`` and :func:`check_moving_obstacles` once all obstacles are read. Every problem
raises :class:`~hvff_gym.workspace.model.WorkspaceError` naming the file, the field, the
value and the fix.

The format, as a file writes it (``start_delay_s``, ``on_block``, ``mass_kg`` and
``max_force_n`` optional, with the defaults 0, ``"wait"``, 20 kg and 400 N; a waypoint
path's ``mode`` and ``dwell_s``, the pause at each waypoint reached, optional too, defaults
``"loop"`` and 0)::

    {"vertices": [[7.0, 5.0], [9.0, 5.0], [9.0, 5.3], [7.0, 5.3]], "known": false,
     "motion": {"type": "waypoints", "waypoints": [[8.0, 5.15], [12.0, 5.15]],
                "speed_mps": 0.3, "mode": "ping-pong", "start_delay_s": 0.0,
                "on_block": "wait", "dwell_s": 2.0}}
    "motion": {"type": "velocity", "velocity_mps": [0.2, 0.1], "mass_kg": 70.0,
               "max_force_n": 150.0}
    "motion": {"type": "random-walk", "speed_mps": 0.2, "turn_every_s": 2.0}
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import shapely
from shapely.geometry import Point, Polygon

from hvff_gym.workspace.model import (
    DEFAULT_MOVING_FORCE_N,
    DEFAULT_MOVING_MASS_KG,
    MAX_MOVING_FORCE_N,
    MAX_MOVING_MASS_KG,
    MAX_OBSTACLE_SPEED_MPS,
    MAX_START_DELAY_S,
    MAX_WAYPOINTS,
    MOTION_TYPES,
    ON_BLOCK_CHOICES,
    WAYPOINT_MODES,
    Motion,
    MovingObstacle,
    Obstacle,
    StartPose,
    WorkspaceError,
)
from hvff_gym.workspace.parse import _mapping, _number, _point, _type_name

_COMMON_KEYS = ("start_delay_s", "on_block", "mass_kg", "max_force_n")
_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "waypoints": (("type", "waypoints", "speed_mps"), ("mode", "dwell_s", *_COMMON_KEYS)),
    "velocity": (("type", "velocity_mps"), _COMMON_KEYS),
    "random-walk": (("type", "speed_mps", "turn_every_s"), _COMMON_KEYS),
}
"""Required and optional keys of each motion type."""


def _speed(value: Any, src: str, path: str) -> float:
    speed = _number(value, src, path)
    if not 0.0 < speed <= MAX_OBSTACLE_SPEED_MPS:
        raise WorkspaceError(
            src,
            path,
            f"speed must be positive and at most {MAX_OBSTACLE_SPEED_MPS:g} m/s",
            speed,
            "give the speed in metres per second, e.g. 0.3",
        )
    return speed


def _positive(value: Any, src: str, path: str, limit: float, what: str, example: str) -> float:
    """``value`` as a number in (0, ``limit``], else an error naming ``what`` and the fix."""
    number = _number(value, src, path)
    if not 0.0 < number <= limit:
        raise WorkspaceError(
            src, path, f"{what} must be positive and at most {limit:,.0f}", number, example
        )
    return number


def _dwell(value: Any, src: str, path: str) -> float:
    dwell = _number(value, src, path)
    if not 0.0 <= dwell <= MAX_START_DELAY_S:
        raise WorkspaceError(
            src,
            path,
            f"dwell at a waypoint must be within [0, {MAX_START_DELAY_S:g}] s",
            dwell,
            "give the pause in seconds, e.g. 0 (none) or 3.0",
        )
    return dwell


def _choice(value: Any, choices: tuple[str, ...], src: str, path: str) -> Any:
    if value not in choices:
        raise WorkspaceError(
            src, path, "unknown value", value, f"use one of {', '.join(map(repr, choices))}"
        )
    return value


def moving_obstacle(
    vertices: tuple[tuple[float, float], ...],
    poly: Polygon,
    raw: Any,
    src: str,
    path: str,
    width: float,
    height: float,
) -> MovingObstacle:
    """The moving obstacle of ``vertices`` (valid, inside the field) and its ``motion``
    object ``raw``, validated alone (its fit among the others: :func:`check_moving_obstacles`).

    Raises:
        WorkspaceError: for a concave polygon or a bad motion.
    """
    if poly.convex_hull.area - poly.area > 1e-9 * max(1.0, poly.area):
        raise WorkspaceError(
            src,
            f"{path}.vertices",
            "a moving obstacle must be convex",
            [list(v) for v in vertices],
            "split it into convex obstacles, each with the same motion",
        )
    mpath = f"{path}.motion"
    if not isinstance(raw, Mapping) or "type" not in raw:
        _mapping(raw, src, mpath, ("type",))  # raises the usual message
    kind = _choice(raw["type"], MOTION_TYPES, src, f"{mpath}.type")
    required, optional = _KEYS[kind]
    m = _mapping(raw, src, mpath, required, optional)
    delay = _number(m.get("start_delay_s", 0.0), src, f"{mpath}.start_delay_s")
    if not 0.0 <= delay <= MAX_START_DELAY_S:
        raise WorkspaceError(
            src,
            f"{mpath}.start_delay_s",
            f"start delay must be within [0, {MAX_START_DELAY_S:g}] s",
            delay,
            "give the delay in seconds, e.g. 0 or 2.5",
        )
    on_block = _choice(m.get("on_block", "wait"), ON_BLOCK_CHOICES, src, f"{mpath}.on_block")
    mass = _positive(
        m.get("mass_kg", DEFAULT_MOVING_MASS_KG), src, f"{mpath}.mass_kg",
        MAX_MOVING_MASS_KG, "mass [kg]", "give the mass in kilograms, e.g. 20",
    )  # fmt: skip
    force = _positive(
        m.get("max_force_n", DEFAULT_MOVING_FORCE_N), src, f"{mpath}.max_force_n",
        MAX_MOVING_FORCE_N, "force limit [N]", "give the force in newtons, e.g. 400",
    )  # fmt: skip
    common: dict[str, Any] = {
        "start_delay_s": delay, "on_block": on_block, "mass_kg": mass, "max_force_n": force,
    }  # fmt: skip
    if kind == "waypoints":
        motion = Motion(
            kind,
            speed_mps=_speed(m["speed_mps"], src, f"{mpath}.speed_mps"),
            waypoints=_waypoints(m["waypoints"], src, f"{mpath}.waypoints", width, height),
            mode=_choice(m.get("mode", "loop"), WAYPOINT_MODES, src, f"{mpath}.mode"),
            dwell_s=_dwell(m.get("dwell_s", 0.0), src, f"{mpath}.dwell_s"),
            **common,
        )
    elif kind == "velocity":
        v = _point(m["velocity_mps"], src, f"{mpath}.velocity_mps", "a velocity [vx, vy]")
        _speed(math.hypot(*v), src, f"{mpath}.velocity_mps")
        motion = Motion(kind, speed_mps=math.hypot(*v), velocity_mps=v, **common)
    else:
        every = _number(m["turn_every_s"], src, f"{mpath}.turn_every_s")
        if not 0.0 < every <= MAX_START_DELAY_S:
            raise WorkspaceError(
                src,
                f"{mpath}.turn_every_s",
                f"time between turns must be positive and at most {MAX_START_DELAY_S:g} s",
                every,
                "give it in seconds, e.g. 2.0",
            )
        motion = Motion(
            kind,
            speed_mps=_speed(m["speed_mps"], src, f"{mpath}.speed_mps"),
            turn_every_s=every,
            **common,
        )
    return MovingObstacle(vertices=vertices, motion=motion)


def _waypoints(
    raw: Any, src: str, path: str, width: float, height: float
) -> tuple[tuple[float, float], ...]:
    if not isinstance(raw, (list, tuple)) or not 2 <= len(raw) <= MAX_WAYPOINTS:
        raise WorkspaceError(
            src,
            path,
            f"expected a list of 2 to {MAX_WAYPOINTS} points, found "
            + (f"{len(raw)}" if isinstance(raw, (list, tuple)) else _type_name(raw)),
            raw,
            "write [[x0, y0], [x1, y1], ...]; the first is where the vertices put the obstacle",
        )
    points = tuple(_point(p, src, f"{path}[{k}]") for k, p in enumerate(raw))
    for k, (x, y) in enumerate(points):
        if not (0.0 <= x <= width and 0.0 <= y <= height):
            raise WorkspaceError(
                src,
                f"{path}[{k}]",
                f"waypoint outside the field [0, {width:g}] x [0, {height:g}]",
                [x, y],
                "move it inside size_m",
            )
        if k and points[k - 1] == points[k]:
            raise WorkspaceError(
                src, f"{path}[{k}]", f"repeats waypoint {k - 1}", [x, y], "remove the duplicate"
            )
    return points


def swept_hull(vertices: Any, a: tuple[float, float], b: tuple[float, float]) -> Polygon:
    """The region a convex polygon covers when shifted from offset ``a`` to offset ``b`` [m]:
    the convex hull of both poses (exact for a convex polygon)."""
    coords = [(x + a[0], y + a[1]) for x, y in vertices] + [
        (x + b[0], y + b[1]) for x, y in vertices
    ]
    return shapely.convex_hull(shapely.MultiPoint(coords))


def check_moving_obstacles(
    moving: tuple[MovingObstacle, ...],
    moving_at: list[int],
    obstacles: tuple[Obstacle, ...],
    static_at: list[int],
    start: StartPose,
    radius_m: float,
    size_m: tuple[float, float],
    src: str,
) -> None:
    """Refuse a moving obstacle that does not fit its path or blocks the start.

    A waypoint path must keep the polygon inside the field and clear of every static
    obstacle along each leg (the closing leg too for ``"loop"``); a velocity or random walk
    must start clear of them. The robot's start must be at least its radius from every
    moving obstacle at its start pose.

    Raises:
        WorkspaceError: naming the obstacle's field in the file.
    """
    statics = [o.polygon for o in obstacles]
    for i, m in zip(moving_at, moving, strict=True):
        path = f"obstacles[{i}]"
        motion = m.motion
        w0 = motion.waypoints[0] if motion.waypoints else (0.0, 0.0)
        offsets = [(x - w0[0], y - w0[1]) for x, y in motion.waypoints] or [(0.0, 0.0)]
        legs = list(range(max(1, len(offsets) - 1)))
        if motion.type == "waypoints" and motion.mode == "loop":
            legs.append(len(offsets) - 1)
        for k in legs:
            a, b = offsets[k], offsets[(k + 1) % len(offsets)]
            region = swept_hull(m.vertices, a, b)
            where = (
                f"{path}.motion.waypoints[{k}]"
                if motion.type == "waypoints"
                else f"{path}.vertices"
            )
            what = (
                f"the obstacle moved from waypoint {k} to {(k + 1) % len(offsets)}"
                if motion.type == "waypoints"
                else "the obstacle at its start"
            )
            x0, y0, x1, y1 = region.bounds
            width, height = size_m
            if x0 < 0.0 or y0 < 0.0 or x1 > width or y1 > height:
                raise WorkspaceError(
                    src,
                    where,
                    f"{what} leaves the field",
                    [round(c, 6) for c in region.bounds],
                    "move the waypoints (or the vertices) so that the whole polygon stays inside",
                )
            for j, s in zip(static_at, statics, strict=True):
                if region.intersects(s):
                    raise WorkspaceError(
                        src,
                        where,
                        f"{what} meets obstacles[{j}]",
                        list(motion.waypoints[k]) if motion.waypoints else list(m.vertices[0]),
                        "move the path or the static obstacle apart (a moving obstacle never "
                        "enters a static one)",
                    )
        d = m.polygon.distance(Point(start.x, start.y))
        if d < radius_m:
            raise WorkspaceError(
                src,
                "start",
                f"start is {d:.3f} m from {path} (a moving obstacle, at its start pose), closer "
                f"than the robot radius {radius_m:g} m",
                [start.x, start.y],
                "move the start or the obstacle apart",
            )
